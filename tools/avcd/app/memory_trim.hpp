// Start-up memory hygiene for the daemon (Linux only; docs/avcd.md "Memory budget"):
// the malloc arenas and the file pages that only start-up touched.
#pragma once

#include <cstddef>

namespace avcd {

/// What release_startup_file_pages() did.
struct FilePageRelease {
  std::size_t mappings = 0;  ///< read-only file mappings released
  std::size_t bytes = 0;     ///< their resident bytes before (what start-up had touched)
  bool ok = false;           ///< /proc/self/smaps was readable
};

/// Unmaps from this process the resident pages of every read-only, never-written file mapping
/// (the libraries' text and read-only data, the executable's): pages that only the dynamic
/// loader and the static constructors touched (OpenCV's dnn and protobuf registrations, the
/// libraries' relocation-free parts) stop counting in the resident set; code that runs later
/// faults its pages back from the page cache. Mappings with any written (anonymous, copy-on-
/// write) page are skipped, so no content is lost (MADV_DONTNEED on a clean private file
/// mapping re-reads the file). Call once, after start-up and before the threads start.
FilePageRelease release_startup_file_pages();

}  // namespace avcd
