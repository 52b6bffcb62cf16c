// ASF/AMC: the ASF reader (io/asf_reader.h), the Acclaim layout that turns it into the archive's
// skeleton (io/acclaim_layout.h, with the kinematics), then the AMC reader (io/amc_reader.h).
#include "io/asf_amc_reader.h"

#include <string>
#include <utility>

#include "io/acclaim_layout.h"
#include "io/amc_reader.h"
#include "io/asf_reader.h"
#include "io/file_text.h"
#include "motion/pose_channels.h"

namespace mocarc::io {

Result<MotionFile> read_asf_amc(std::string_view asf_text, std::string_view asf_name,
                                std::string_view amc_text, std::string_view amc_name) {
  Result<acclaim::AsfSkeleton> asf = acclaim::read_asf(asf_text, asf_name);
  if (!asf) return asf.error();
  acclaim::Layout layout = acclaim::build_layout(*asf);
  const Status valid = layout.skeleton.validate();
  if (!valid) {
    return make_error(ErrorCode::kInvalidInput,
                      std::string(asf_name) + ": " + valid.error().message);
  }
  Result<motion::Clip> clip = acclaim::read_amc(amc_text, amc_name, layout, asf->radians_per_unit);
  if (!clip) return clip.error();
  MotionFile file;
  file.source_channel_count = layout.values_per_frame;
  file.skeleton = std::move(layout.skeleton);
  file.clip = std::move(*clip);
  // AMC's angles are about the ASF's axes, not the channels' (L = C M C^-1): follow the
  // rotations themselves.
  file.clip.euler_anchors = motion::PoseChannels(file.skeleton).continuous_anchors(file.clip);
  file.format = "asf-amc";
  return file;
}

Result<MotionFile> read_asf_amc_files(const std::string& asf_path, const std::string& amc_path) {
  Result<std::string> asf_text = read_file_text(asf_path);
  if (!asf_text) return asf_text.error();
  Result<std::string> amc_text = read_file_text(amc_path);
  if (!amc_text) return amc_text.error();
  return read_asf_amc(*asf_text, asf_path, *amc_text, amc_path);
}

}  // namespace mocarc::io
