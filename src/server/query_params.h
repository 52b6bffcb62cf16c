// The query of a request target ("/clips?name=cmu%2F*&limit=2") as decoded parameters: split
// at '&', each at its first '=', with %XX escapes and '+' (a space, as forms send it) decoded.
// A malformed escape is kept as written, so that the route reports the value it was given.
#pragma once

#include <string_view>

#include "server/api.h"

namespace mocarc::server {

QueryParams parse_query(std::string_view target);

}  // namespace mocarc::server
