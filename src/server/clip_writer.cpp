#include "server/clip_writer.h"

#include <nlohmann/json.hpp>

#include "server/multipart.h"
#include "server/request_params.h"
#include "service/clip_json.h"
#include "service/ingest.h"

namespace mocarc::server {

namespace {

ApiResponse json_answer(int status, const nlohmann::json& doc) {
  ApiResponse response;
  response.status = status;
  response.body = doc.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) + '\n';
  response.endpoint = Endpoint::kUpload;
  return response;
}

// The last segment of a clip's name, for the file name its messages cite ("02_01.bvh:12:3").
std::string base_name(const std::string& name) {
  const std::size_t slash = name.rfind('/');
  return slash == std::string::npos ? name : name.substr(slash + 1);
}

bool ends_with(const std::string& s, std::string_view suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// The source an upload's body holds: BVH text, or an .amc and its .asf as form parts.
Result<service::SourceText> source_of(const std::string& name, const ApiRequest& request) {
  service::SourceText source;
  source.name = name;
  const auto boundary = multipart_boundary(request.content_type);
  if (!boundary) {
    source.path = base_name(name) + ".bvh";
    source.text = std::string(request.body);
    return source;
  }
  auto parts = parse_multipart(request.body, *boundary);
  if (!parts) return parts.error();
  const FormPart* amc = nullptr;
  const FormPart* asf = nullptr;
  const FormPart* bvh = nullptr;
  for (const FormPart& part : *parts) {
    if (part.name == "amc" || ends_with(part.filename, ".amc")) amc = &part;
    if (part.name == "asf" || ends_with(part.filename, ".asf")) asf = &part;
    if (part.name == "bvh" || ends_with(part.filename, ".bvh")) bvh = &part;
  }
  auto file_name = [&](const FormPart& part, std::string_view extension) {
    return part.filename.empty() ? base_name(name) + std::string(extension) : part.filename;
  };
  if (bvh && !amc && !asf) {
    source.path = file_name(*bvh, ".bvh");
    source.text = std::string(bvh->data);
    return source;
  }
  if (!amc || !asf) {
    return make_error(ErrorCode::kInvalidInput,
                      "a multipart upload holds a part 'bvh', or the parts 'amc' and 'asf' "
                      "(or files named *.bvh, *.amc and *.asf)");
  }
  source.path = file_name(*amc, ".amc");
  source.text = std::string(amc->data);
  source.asf_path = file_name(*asf, ".asf");
  source.asf_text = std::string(asf->data);
  return source;
}

}  // namespace

Result<std::unique_ptr<ClipWriter>> ClipWriter::open(const std::string& db_path) {
  auto archive = store::Archive::open(db_path, store::Archive::OpenMode::kMustExist);
  if (!archive) return archive.error();
  return std::unique_ptr<ClipWriter>(new ClipWriter(std::move(*archive)));
}

ApiResponse ClipWriter::put(const std::string& collection, const std::string& name,
                            const ApiRequest& request) {
  auto response = [&]() -> ApiResponse {
    for (auto it = request.params.begin(); it != request.params.end(); ++it) {
      const std::string& key = it->first;
      if (key != "tolerance" && key != "target_distortion" && key != "shell_distance" &&
          key != "units" && key != "replace") {
        return error_response(400, "unknown parameter '" + key +
                                       "' (this path takes tolerance, target_distortion, "
                                       "shell_distance, units, replace)");
      }
      if (request.params.count(key) > 1) {
        return error_response(400, "parameter '" + key + "' is given more than once");
      }
    }
    service::IngestOptions options;
    options.collection = collection;
    options.units = param(request.params, "units");
    const std::string replace = param(request.params, "replace");
    if (!replace.empty() && replace != "0" && replace != "1") {
      return error_response(400, "replace '" + replace + "': expected 0 or 1");
    }
    options.replace = replace == "1";
    options.jobs = 1;
    auto target = service::TargetSpec::parse_options(param(request.params, "tolerance"),
                                                     param(request.params, "target_distortion"),
                                                     param(request.params, "shell_distance"));
    if (!target) return error_response(400, target.error().message);
    options.target = *target;
    if (Status st = options.validate(); !st) return error_response(400, st.error().message);
    if (name.empty()) return error_response(400, "the clip's name is empty");

    auto source = source_of(name, request);
    if (!source) return error_response(400, source.error().message);

    const std::lock_guard lock(mutex_);
    const service::IngestFileResult result = service::ingest_text(*archive_, *source, options);
    if (result.outcome == service::IngestOutcome::kFailed) {
      return error_response(result.conflict ? 409 : 400, result.reason);
    }
    auto record = archive_->find_clip(collection, name);
    if (!record || !*record) {
      return error_response(
          500, "the clip " + collection + "/" + name + " was archived but cannot be read back");
    }
    auto segments = archive_->clip_segments((*record)->id);
    if (!segments) return error_response(500, segments.error().message);
    const bool created = result.outcome != service::IngestOutcome::kUnchanged;
    ApiResponse answer =
        json_answer(created ? 201 : 200, service::clip_detail_json(**record, *segments));
    answer.headers.emplace_back("Location", "/clips/" + std::to_string((*record)->id));
    return answer;
  }();
  response.endpoint = Endpoint::kUpload;
  return response;
}

ApiResponse ClipWriter::remove(const std::string& id_or_name, const QueryParams& params) {
  auto response = [&]() -> ApiResponse {
    if (!params.empty()) {
      return error_response(
          400, "unknown parameter '" + params.begin()->first + "' (this path takes none)");
    }
    const std::lock_guard lock(mutex_);
    auto record = archive_->resolve_clip(id_or_name);
    if (!record) {
      return error_response(record.error().code == ErrorCode::kNotFound ? 404 : 400,
                            record.error().message);
    }
    if (Status st = archive_->remove_clip(record->id); !st) {
      return error_response(st.error().code == ErrorCode::kNotFound ? 404 : 500,
                            st.error().message);
    }
    return json_answer(200,
                       {{"removed", record->collection + "/" + record->name}, {"id", record->id}});
  }();
  response.endpoint = Endpoint::kClip;
  return response;
}

}  // namespace mocarc::server
