//! Allocator settings for a long-running mapper.
//!
//! Each scan allocates and frees tens of megabytes of temporaries. glibc's
//! defaults hand large buffers back to the kernel (`munmap`, heap trimming) and
//! take them again on the next scan, one zeroed page fault per 4 KiB. Keeping
//! freed memory in the heap for the next scan removes most of those faults
//! (35k → 5k minor faults over the 10 SemanticKITTI scans of `mlmap bench`);
//! peak RSS stayed at about 100 MB.
//!
//! The library never calls this: the setting is process-wide, so each binary
//! (the `mlmap` command, the ROS nodes) opts in at the start of `main`.

use std::sync::Once;

/// Buffers up to this size come from the heap, where freed ones are reused.
#[cfg(all(target_os = "linux", target_env = "gnu"))]
const MMAP_THRESHOLD: libc::c_int = 32 << 20;
/// Free memory at the heap top that glibc keeps rather than returns.
#[cfg(all(target_os = "linux", target_env = "gnu"))]
const TRIM_THRESHOLD: libc::c_int = 512 << 20;

/// Applies the settings once per process (a no-op outside glibc).
pub fn keep_freed_buffers() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        #[cfg(all(target_os = "linux", target_env = "gnu"))]
        // SAFETY: mallopt only changes allocator parameters; both values are in glibc's accepted ranges.
        unsafe {
            libc::mallopt(libc::M_MMAP_THRESHOLD, MMAP_THRESHOLD);
            libc::mallopt(libc::M_TRIM_THRESHOLD, TRIM_THRESHOLD);
        }
    });
}
