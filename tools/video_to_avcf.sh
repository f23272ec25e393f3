#!/usr/bin/env bash
# Converts an ordinary video into the camera replay format (.avcf, GRAY8; formats.hpp) with
# Debian's ffmpeg: ffmpeg decodes to 8-bit luma (-pix_fmt gray) and avcf_write.py adds the file
# header and one frame record per frame with t_ns = t0 + index * period.
#
#   tools/video_to_avcf.sh IN.mp4 OUT.avcf [--fps F] [--start S] [--duration D]
#                          [--crop W:H:X:Y] [--scale W:H] [--t0-ns T]
#
#   --fps F       output frame rate (frames are resampled by ffmpeg); default: the video's rate
#   --start S     skip the first S seconds;  --duration D  convert at most D seconds
#   --crop/--scale  ffmpeg crop / scale filters, applied in that order
#   --t0-ns T     time of the first frame on the recording clock (ns), default 0
# Example: tools/video_to_avcf.sh ../shared/data/traffic_cctv_640x360_25fps.mp4 /tmp/cctv.avcf
set -euo pipefail

usage() { sed -n '2,13p' "$0" | sed 's/^# \{0,1\}//' >&2; exit 2; }
[ $# -ge 2 ] || usage
in=$1 out=$2; shift 2
fps="" start="" duration="" crop="" scale="" t0=0
while [ $# -gt 0 ]; do
  case $1 in
    --fps) fps=$2; shift 2;;
    --start) start=$2; shift 2;;
    --duration) duration=$2; shift 2;;
    --crop) crop=$2; shift 2;;
    --scale) scale=$2; shift 2;;
    --t0-ns) t0=$2; shift 2;;
    -h|--help) usage;;
    *) echo "video_to_avcf: unknown option '$1'" >&2; usage;;
  esac
done

for tool in ffmpeg ffprobe; do
  command -v $tool >/dev/null || { echo "video_to_avcf: $tool not found (apt-get install ffmpeg)" >&2; exit 3; }
done
[ -r "$in" ] || { echo "video_to_avcf: cannot read input video '$in'" >&2; exit 2; }
here=$(cd "$(dirname "$0")" && pwd)
py=python3
[ -x /usr/bin/python3 ] && py=/usr/bin/python3

filters=()
[ -n "$crop" ] && filters+=("crop=$crop")
[ -n "$scale" ] && filters+=("scale=$scale")
[ -n "$fps" ] && filters+=("fps=$fps")
vf=$(IFS=,; echo "${filters[*]:-}")

# Output size and rate: probe the filtered stream itself (one frame), so crop/scale/fps are honoured.
probe_args=(-v error -select_streams v:0 -show_entries stream=width,height,r_frame_rate -of csv=p=0)
if [ -n "$vf" ]; then
  info=$(ffprobe "${probe_args[@]}" -f lavfi "movie=$(printf '%s' "$in" | sed "s/[:',\\\\]/\\\\&/g"),$vf" 2>/dev/null || true)
else
  info=$(ffprobe "${probe_args[@]}" "$in" 2>/dev/null || true)
fi
[ -n "$info" ] || { echo "video_to_avcf: ffprobe found no video stream in '$in'" >&2; exit 2; }
IFS=, read -r width height rate <<<"$info"
num=${rate%/*} den=${rate#*/}
[ "$den" = "$rate" ] && den=1
if [ -z "$num" ] || [ "$num" = 0 ]; then echo "video_to_avcf: unknown frame rate in '$in'" >&2; exit 2; fi
period_ns=$(( (1000000000 * den + num / 2) / num ))

ff=(ffmpeg -v error -nostdin)
[ -n "$start" ] && ff+=(-ss "$start")
ff+=(-i "$in")
[ -n "$duration" ] && ff+=(-t "$duration")
[ -n "$vf" ] && ff+=(-vf "$vf")
ff+=(-an -f rawvideo -pix_fmt gray -)

"${ff[@]}" | "$py" "$here/avcf_write.py" --width "$width" --height "$height" --period-ns "$period_ns" --t0-ns "$t0" "$out"
