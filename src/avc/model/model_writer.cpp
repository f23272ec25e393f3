#include "avc/model/model_writer.hpp"

#include <cstdarg>
#include <cstdio>
#include <cstring>

#include "avc/common/geometry.hpp"
#include "avc/model/blob_reader.hpp"
#include "avc/rec/formats.hpp"

namespace avc::model {
namespace {

#if defined(__GNUC__)
__attribute__((format(printf, 2, 3)))
#endif
Status
invalid(std::span<char> message, const char* fmt, ...) {
  if (!message.empty()) {
    va_list ap;
    va_start(ap, fmt);
    std::vsnprintf(message.data(), message.size(), fmt, ap);
    va_end(ap);
  }
  return Status::InvalidArgument;
}

std::uint32_t align_up(std::uint64_t v) {
  return static_cast<std::uint32_t>((v + kSectionAlign - 1) / kSectionAlign * kSectionAlign);
}

void put_f32s(std::vector<std::uint8_t>& out, std::uint32_t at, const std::vector<float>& v) {
  for (std::size_t i = 0; i < v.size(); ++i) store_f32le(&out[at + 4 * i], v[i]);
}
void put_u32s(std::vector<std::uint8_t>& out, std::uint32_t at, const std::vector<std::uint32_t>& v) {
  for (std::size_t i = 0; i < v.size(); ++i) store_u32le(&out[at + 4 * i], v[i]);
}

}  // namespace

std::uint32_t ModelData::geom_dims() const { return geom_dims_of(geom_layout, geom_profile_bins); }

namespace {

Status check_model(const ModelData& m, std::span<char> message) {
  const std::size_t C = m.class_ids.size();
  const std::size_t K = m.vocab_size;
  const std::size_t G = m.geom_dims();
  const std::size_t D = m.feature_dims();
  const std::size_t N = m.vfh_labels.size();
  if (m.model_id.empty() || m.model_id.size() >= kModelIdBytes)
    return invalid(message, "model id must have 1..31 characters");
  for (const char c : m.model_id) {
    if (c < 0x20 || c >= 0x7F) return invalid(message, "model id must be printable ASCII");
  }
  if (C == 0 || C > kMaxClasses) return invalid(message, "class count %zu outside 1..%u", C, kMaxClasses);
  for (std::size_t c = 0; c < C; ++c) {
    if (m.class_ids[c] < 0 || m.class_ids[c] >= kNumClasses)
      return invalid(message, "class id %d unknown", m.class_ids[c]);
    for (std::size_t d = 0; d < c; ++d) {
      if (m.class_ids[d] == m.class_ids[c]) return invalid(message, "class id %d twice", m.class_ids[c]);
    }
  }
  if (K == 0 || K > kMaxVocab) return invalid(message, "vocabulary size %zu outside 1..%u", K, kMaxVocab);
  if (m.vocabulary.size() != K * kFpfhDims)
    return invalid(message, "vocabulary has %zu floats, need K x 33", m.vocabulary.size());
  if (m.idf.size() != K) return invalid(message, "idf has %zu entries, need K", m.idf.size());
  if (m.index_offsets.size() != K + 1) return invalid(message, "index offsets need K + 1 entries");
  if (m.targets.empty()) return invalid(message, "no vote targets");
  if (m.svm_weights.size() != C * D || m.svm_bias.size() != C)
    return invalid(message, "SVM needs C x D weights and C biases");
  if (m.feature_scale.size() != 2 * (K + kVfhDims)) return invalid(message, "feature scale needs (K + 308) x 2 floats");
  if (m.geom_scale.size() != 2 * G) return invalid(message, "geometry scale needs G x 2 floats");
  if (G > kMaxGeomDims) return invalid(message, "too many geometry dims");
  if (N == 0 || m.vfh_database.size() != N * kVfhDims) return invalid(message, "VFH database needs N >= 1 rows of 308");
  if (m.params.size() > kMaxParams) return invalid(message, "too many parameters");
  if (!(m.min_confidence >= 0.f && m.min_confidence <= 1.f)) {  // NaN fails too
    return invalid(message, "minimum confidence %g outside [0, 1]", static_cast<double>(m.min_confidence));
  }
  return Status::Ok;
}

struct Sec {
  SectionId id;
  std::uint64_t count, elem;
};

// The sections in file order, with their element counts and sizes.
std::array<Sec, kNumSections> section_list(const ModelData& m) {
  const std::size_t C = m.class_ids.size(), K = m.vocab_size, G = m.geom_dims(), D = m.feature_dims(),
                    N = m.vfh_labels.size();
  return {{
      {SectionId::Params, m.params.size(), kParamEntryBytes},
      {SectionId::Classes, C, kClassNameBytes},
      {SectionId::Vocabulary, K, 4 * kFpfhDims},
      {SectionId::Idf, K, 4},
      {SectionId::IndexOffsets, K + 1, 4},
      {SectionId::Postings, m.postings.size(), kPostingBytes},
      {SectionId::Targets, m.targets.size(), 4},
      {SectionId::SvmWeights, C, 4ull * D},
      {SectionId::SvmBias, C, 4},
      {SectionId::FeatureScale, K + kVfhDims, 8},
      {SectionId::GeomScale, G, 8},
      {SectionId::VfhDatabase, N, 4 * kVfhDims},
      {SectionId::VfhLabels, N, 4},
  }};
}

void write_header(const ModelData& m, std::uint64_t total, std::uint32_t table_offset, std::vector<std::uint8_t>& o) {
  const std::size_t C = m.class_ids.size(), K = m.vocab_size, G = m.geom_dims(), D = m.feature_dims(),
                    N = m.vfh_labels.size();
  std::memcpy(&o[hdr::kMagic], kMagic.data(), kMagic.size());
  store_u16le(&o[hdr::kVersion], kFormatVersion);
  store_u16le(&o[hdr::kHeaderSize], static_cast<std::uint16_t>(kHeaderBytes));
  store_u32le(&o[hdr::kByteOrder], kByteOrderMark);
  store_u64le(&o[hdr::kTotalBytes], total);
  std::memcpy(&o[hdr::kModelId], m.model_id.data(), m.model_id.size());
  store_u32le(&o[hdr::kSectionCount], kNumSections);
  store_u32le(&o[hdr::kSectionTable], table_offset);
  store_u32le(&o[hdr::kClassCount], static_cast<std::uint32_t>(C));
  store_u32le(&o[hdr::kVocabSize], static_cast<std::uint32_t>(K));
  store_u32le(&o[hdr::kDescriptorDims], kFpfhDims);
  store_u32le(&o[hdr::kVfhDimsField], kVfhDims);
  store_u32le(&o[hdr::kGeomDims], static_cast<std::uint32_t>(G));
  store_u32le(&o[hdr::kFeatureDims], static_cast<std::uint32_t>(D));
  store_u32le(&o[hdr::kVfhDbCount], static_cast<std::uint32_t>(N));
  store_u32le(&o[hdr::kVoteTargetKind], static_cast<std::uint32_t>(m.vote_target_kind));
  store_u32le(&o[hdr::kVoteTargetCount], static_cast<std::uint32_t>(m.targets.size()));
  store_u32le(&o[hdr::kPostingsCount], static_cast<std::uint32_t>(m.postings.size()));
  store_u32le(&o[hdr::kDefaultHead], static_cast<std::uint32_t>(m.default_head));
  store_u32le(&o[hdr::kVfhKnn], m.vfh_knn);
  store_u32le(&o[hdr::kParamCount], static_cast<std::uint32_t>(m.params.size()));
  store_u32le(&o[hdr::kGeomLayout], static_cast<std::uint32_t>(m.geom_layout));
  store_u32le(&o[hdr::kGeomProfileBins], m.geom_profile_bins);
  store_u32le(&o[hdr::kScalingKind], static_cast<std::uint32_t>(m.scaling_kind));
  store_f32le(&o[hdr::kSoftmaxT], m.softmax_temperature);
  store_u32le(&o[hdr::kTrainVehicles], m.train_vehicles);
  store_f32le(&o[hdr::kMinConfidence], m.min_confidence);
}

void write_sections(const ModelData& m, const std::array<Sec, kNumSections>& secs,
                    const std::array<std::uint32_t, kNumSections>& offsets, std::uint32_t table_offset,
                    std::vector<std::uint8_t>& o) {
  const std::size_t C = m.class_ids.size();
  for (std::size_t s = 0; s < secs.size(); ++s) {
    std::uint8_t* e = &o[table_offset + s * kSectionEntryBytes];
    store_u32le(e, static_cast<std::uint32_t>(secs[s].id));
    store_u32le(e + 4, offsets[s]);
    store_u32le(e + 8, static_cast<std::uint32_t>(secs[s].count * secs[s].elem));
    store_u32le(e + 12, static_cast<std::uint32_t>(secs[s].count));
  }
  // Sections, in the order of `secs`.
  {
    std::uint32_t at = offsets[0];
    for (std::size_t i = 0; i < m.params.size(); ++i, at += kParamEntryBytes) {
      const Param& p = m.params[i];
      std::memcpy(&o[at], p.key.data(), kParamKeyBytes);
      store_u32le(&o[at + kParamKeyBytes], static_cast<std::uint32_t>(p.type));
      store_u32le(&o[at + kParamKeyBytes + 4], p.bits);
    }
  }
  for (std::size_t c = 0; c < C; ++c) {
    const char* name = kClassNames[m.class_ids[c]];
    std::memcpy(&o[offsets[1] + c * kClassNameBytes], name, std::strlen(name));
  }
  put_f32s(o, offsets[2], m.vocabulary);
  put_f32s(o, offsets[3], m.idf);
  put_u32s(o, offsets[4], m.index_offsets);
  for (std::size_t i = 0; i < m.postings.size(); ++i) {
    store_u32le(&o[offsets[5] + 8 * i], m.postings[i].target);
    store_f32le(&o[offsets[5] + 8 * i + 4], m.postings[i].weight);
  }
  put_u32s(o, offsets[6], m.targets);
  put_f32s(o, offsets[7], m.svm_weights);
  put_f32s(o, offsets[8], m.svm_bias);
  put_f32s(o, offsets[9], m.feature_scale);
  put_f32s(o, offsets[10], m.geom_scale);
  put_f32s(o, offsets[11], m.vfh_database);
  put_u32s(o, offsets[12], m.vfh_labels);
}

}  // namespace

Status build_blob(const ModelData& m, std::vector<std::uint8_t>* out, std::span<char> message) {
  if (!message.empty()) message[0] = '\0';
  if (const Status s = check_model(m, message); s != Status::Ok) return s;
  const std::array<Sec, kNumSections> secs = section_list(m);
  const std::uint32_t table_offset = kHeaderBytes;
  std::uint64_t pos = table_offset + kNumSections * kSectionEntryBytes;
  std::array<std::uint32_t, kNumSections> offsets{};
  for (std::size_t s = 0; s < secs.size(); ++s) {
    pos = align_up(pos);
    offsets[s] = static_cast<std::uint32_t>(pos);
    pos += secs[s].count * secs[s].elem;
  }
  const std::uint64_t total = pos + kCrcBytes;
  if (total > kMaxBlobBytes)
    return invalid(message, "model would be %llu bytes", static_cast<unsigned long long>(total));
  std::vector<std::uint8_t>& o = *out;
  o.assign(static_cast<std::size_t>(total), 0);
  write_header(m, total, table_offset, o);
  write_sections(m, secs, offsets, table_offset, o);
  const std::size_t body = static_cast<std::size_t>(total - kCrcBytes);
  store_u64le(&o[hdr::kContentHash], fnv1a64(&o[kHeaderBytes], body - kHeaderBytes));
  store_u32le(&o[body], rec::crc32(std::span<const std::uint8_t>(o.data(), body)));
  return Status::Ok;
}

}  // namespace avc::model
