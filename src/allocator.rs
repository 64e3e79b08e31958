//! Allocator settings for a long-running mapper.
//!
//! Each scan allocates and frees tens of megabytes of temporaries. glibc's
//! defaults hand large buffers back to the kernel (`munmap`, heap trimming) and
//! take them again on the next scan, one zeroed page fault per 4 KiB: about a
//! sixth of a SemanticKITTI scan's time. Keeping freed memory in the heap for
//! the next scan removes 85 % of those faults (35k → 5k over 10 scans); peak
//! RSS is unchanged.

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
