// The libpq functions the PostgreSQL backend calls, from libpq.so.5 loaded on the first
// PostgreSQL connection rather than linked. Linked, libpq and the twenty libraries it needs
// (Kerberos, LDAP, GnuTLS ...) are mapped and relocated at the start of every mocarc command,
// a tenth of a short extract's time, though most archives are SQLite files
// (docs/architecture.md, "Memory"). Its types and constants still come from libpq-fe.h.
#pragma once

#include <libpq-fe.h>

#include "core/error.h"

namespace mocarc::store {

// clang-format off
#define MOCARC_LIBPQ_FUNCTIONS(X)                                                                \
  X(PQclear) X(PQconnectdbParams) X(PQerrorMessage) X(PQexec) X(PQexecParams) X(PQfinish)      \
  X(PQgetisnull) X(PQgetlength) X(PQgetvalue) X(PQntuples) X(PQreset) X(PQresultErrorField)    \
  X(PQresultErrorMessage) X(PQresultStatus) X(PQsetNoticeProcessor) X(PQstatus)
// clang-format on

// One pointer per function, named as libpq names it.
struct LibPq {
#define MOCARC_LIBPQ_MEMBER(name) decltype(&::name) name = nullptr;
  MOCARC_LIBPQ_FUNCTIONS(MOCARC_LIBPQ_MEMBER)
#undef MOCARC_LIBPQ_MEMBER
};

// Loads the library once per process: every call returns the same table, or the same error
// (kIo, saying which library or function is missing).
Result<const LibPq*> load_libpq();

}  // namespace mocarc::store
