// CameraSpeedSource: which tracks may answer a pass (issue 15, docs/camera.md "Speed tail").
// A track answers one vehicle; but in a queue one camera track can follow two vehicles: the
// first drives off while the one behind it already stands in the view, merged with it in the
// foreground, and the track's features settle on the second vehicle as the first leaves (seen
// on `avc-sim session --vehicles 8 --classes bike,suv --motion stop_and_go --seed 1`: track 1
// measured the grey SUV through its pass, then stood with the black SUV behind it and measured
// that one through its pass, to 2 % of the truth; the black SUV, denied the used track, got a
// fragment: -34 %). The vehicle a track answered for has its back at x = 0 when its pass ends
// and leaves the view after travelling view_x_max_m more; so the measurements the track makes
// after it has travelled track_reuse_distance_m (> view_x_max_m) since that pass's end are of
// another vehicle, and may answer that vehicle's pass. A slow vehicle's own track, which goes
// on measuring it for seconds after its pass, never gets that far (speed_test:
// StreamedMeasurementsAnswerBeforeTheTrackFinishes, AQueueOfTwoVehiclesOnOneTrack).
// No allocation: a fixed ring of the tracks that answered.
#include <algorithm>

#include "avc/speed/camera_speed_source.hpp"

namespace avc::speed {

bool CameraSpeedSource::id_used(std::uint32_t id) const {
  for (std::size_t i = 0; i < used_n_; ++i)
    if (used_ids_[i].id == id) return true;
  return false;
}

bool CameraSpeedSource::free_at(std::uint32_t id, std::int64_t t_ns) const {
  for (std::size_t i = 0; i < used_n_; ++i)
    if (used_ids_[i].id == id) return cfg_.track_reuse_distance_m > 0.f && t_ns >= used_ids_[i].free_from_ns;
  const Entry* e = entry_of(id);
  return e == nullptr || !e->used;  // an entry used long ago (out of the ring) stays used
}

void CameraSpeedSource::note_used_sample(std::uint32_t id, std::int64_t t_ns, float v) {
  for (std::size_t i = 0; i < used_n_; ++i) {
    UsedTrack& u = used_ids_[i];
    if (u.id != id || t_ns <= u.last_t_ns) continue;
    // the first measurement after the pass is held back to the pass's end (for at most 0.5 s)
    const bool first = u.last_t_ns == u.pass_end_ns;
    const float v0 = first ? v : u.last_v;
    const std::int64_t dt_ns = first ? std::min<std::int64_t>(t_ns - u.last_t_ns, kNsPerSecond / 2) : t_ns - u.last_t_ns;
    u.travelled_m += 0.5 * static_cast<double>(v0 + v) * static_cast<double>(dt_ns) / kNsPerSecond;
    u.last_t_ns = t_ns;
    u.last_v = v;
    if (u.free_from_ns == std::numeric_limits<std::int64_t>::max() && u.travelled_m >= cfg_.track_reuse_distance_m)
      u.free_from_ns = t_ns;
    return;
  }
}

void CameraSpeedSource::mark_used(std::uint32_t id, std::int64_t pass_end_ns) {
  std::size_t slot = used_n_;
  for (std::size_t i = 0; i < used_n_; ++i)
    if (used_ids_[i].id == id) slot = i;
  if (slot == used_n_) {
    slot = used_head_;
    used_head_ = (used_head_ + 1) % kUsedIds;
    if (used_n_ < kUsedIds) ++used_n_;
  }
  UsedTrack& u = used_ids_[slot];
  u = UsedTrack{};
  u.id = id;
  u.pass_end_ns = u.last_t_ns = pass_end_ns;
  for (std::size_t i = 0; i < cfg_.max_tracks; ++i)
    if (ring_[i].occupied && ring_[i].track.id == id) ring_[i].used = true;
  // the measurements already made after the pass (a track handed over when finished)
  const std::size_t oldest = (sample_head_ + cfg_.max_samples - sample_count_) % cfg_.max_samples;
  for (std::size_t k = 0; k < sample_count_; ++k) {
    const Sample& s = samples_[(oldest + k) % cfg_.max_samples];
    if (s.track_id == id && s.t_ns > pass_end_ns) note_used_sample(id, s.t_ns, s.speed_mps);
  }
}

}  // namespace avc::speed
