// avc-fingerprint: what a shipped model was trained on, as today's code computes it. For every
// vehicle of the --data directories (a small fixed simulated subset: tools/build_models.sh) it
// prints the FNV-1a 64 digest of the features the model compiler takes from it -- the front
// end's cloud as avcd emits it (avcd's own pipeline, capture.hpp), the device's descriptors
// (keypoints, FPFH, VFH: core_descriptors) and the geometry block -- and a total digest.
// tools/build_models.sh writes it beside each model (models/NAME.features.txt) and
// tests/model/fingerprint_test.sh compares it with today's code, so that a change to the
// simulator, the front end or the descriptors that would make a shipped model stale fails the
// test command. No PCL (built in the host debug build too).
#include <cinttypes>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "avc/model/model_format.hpp"
#include "compiler.hpp"
#include "data_source.hpp"

namespace avc::tools {
namespace {

template <class T>
std::uint64_t mix(std::uint64_t h, const T* p, std::size_t n) {
  return model::fnv1a64(reinterpret_cast<const std::uint8_t*>(p), n * sizeof(T), h);
}

std::uint64_t sample_digest(const Sample& s) {
  std::uint64_t h = model::kFnvOffset;
  const std::uint32_t counts[4] = {s.desc.points_in, s.desc.points_used, s.desc.normals_undefined, s.desc.keypoints};
  h = mix(h, counts, 4);
  h = mix(h, s.desc.fpfh.data(), s.desc.fpfh.size());
  h = mix(h, s.desc.keypoint_xyz.data(), s.desc.keypoint_xyz.size());
  h = mix(h, s.desc.vfh.data(), s.desc.vfh.size());
  h = mix(h, s.geometry.data(), s.geometry.size());
  return mix(h, &s.xsec_per_m, 1);
}

/// "DIR/v00017" -> "DIR's last component/v00017" (the subset's own names, not the temp path).
std::string short_name(const DatasetEntry& e) {
  const std::size_t b = e.path.rfind('/');
  if (b == std::string::npos || b == 0) return e.name;
  const std::size_t a = e.path.rfind('/', b - 1);
  return e.path.substr(a == std::string::npos ? 0 : a + 1);
}

void usage(std::FILE* f) {
  std::fprintf(f,
               "usage: avc-fingerprint --data DIR [--data DIR ...] [--speed camera|truth|config]\n"
               "  prints one line per vehicle: name class points keypoints digest, then 'total DIGEST'\n"
               "  (FNV-1a 64 of the front-end cloud's core descriptors and geometry; tools/build_models.sh)\n");
}

int run(int argc, char** argv) {
  DataArgs data;
  for (int i = 1; i < argc; ++i) {
    const std::string f = argv[i];
    if (f == "-h" || f == "--help") {
      usage(stdout);
      return 0;
    }
    const auto value = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "avc-fingerprint: %s needs a value\n", f.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    std::string derr;
    if (!data_flag(f, value, &data, &derr)) derr = "unknown option " + f;
    if (!derr.empty()) {
      std::fprintf(stderr, "avc-fingerprint: %s\n", derr.c_str());
      usage(stderr);
      return 2;
    }
  }
  if (data.dirs.empty()) {
    usage(stderr);
    return 2;
  }
  CloudSource source = CloudSource::FrontEnd;
  Dataset ds;
  cloud::FrontEndConfig fe;
  const std::string err = resolve_data(data, false, &source, &ds, &fe);
  if (!err.empty()) {
    std::fprintf(stderr, "avc-fingerprint: %s\n", err.c_str());
    return 1;
  }
  SampleOptions so;
  so.source = source;
  so.descriptors = default_descriptor_config();
  so.quiet = true;
  const std::vector<Sample> samples = compute_samples(ds, so, &core_descriptors);
  std::uint64_t total = model::kFnvOffset;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const Sample& s = samples[i];
    const std::string name = short_name(ds.entries[i]);
    if (!s.ok) {  // the cause without the (temporary) directory it names
      const std::size_t c = s.error.rfind(": ");
      const std::string why = c == std::string::npos ? s.error : s.error.substr(c + 2);
      std::printf("%s %s skipped (%s)\n", name.c_str(), kClassNames[s.class_id], why.c_str());
      total = mix(total, why.data(), why.size());
      continue;
    }
    const std::uint64_t h = sample_digest(s);
    std::printf("%s %s %u %u %016" PRIx64 "\n", name.c_str(), kClassNames[s.class_id], s.desc.points_in,
                s.desc.keypoints, h);
    total = mix(total, &h, 1);
  }
  std::printf("total %016" PRIx64 "\n", total);
  return 0;
}

}  // namespace
}  // namespace avc::tools

int main(int argc, char** argv) { return avc::tools::run(argc, argv); }
