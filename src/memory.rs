//! How the process's C allocator treats freed memory. Every perception frame allocates and
//! frees image-sized buffers (in this crate, in MuJoCo and in Mesa's software rasteriser).
//! By default glibc hands freed memory at the top of a heap back to the kernel as soon as
//! 128 KiB are free, so the next frame faults the same pages in again, zero-filled: on
//! `rco bench-loop` that was a fifth of the process's time in the kernel. Raising the trim
//! threshold keeps those pages in the process; its footprint stays at the loop's peak.
//!
//! Setting the trim threshold also stops glibc from raising its mmap threshold as large
//! blocks are freed (mallopt(3)), so every block over 128 KiB (a 320×240 image is 230–307 KB)
//! would be mapped and unmapped afresh, faulted in page by page, each frame. The mmap
//! threshold is therefore raised too, to glibc's largest: such blocks come from the heap and
//! stay there.

/// The trim threshold set: freed memory is handed back only past 1 GiB free at a heap's top.
pub const TRIM_THRESHOLD_BYTES: i32 = 1 << 30;

/// The mmap threshold set: blocks under 32 MiB (glibc's upper limit on 64-bit) come from the
/// heap (a 1280×720 depth image is 3.7 MB).
pub const MMAP_THRESHOLD_BYTES: i32 = 32 << 20;

/// The environment variable that, set to `0`, leaves glibc's own threshold in place (to
/// measure the difference). A `MALLOC_TRIM_THRESHOLD_` the user set is also left alone, and
/// so is a `MALLOC_MMAP_THRESHOLD_` the user set (the trim threshold is still raised then).
pub const KEEP_FREED_MEMORY_ENV: &str = "RCO_KEEP_FREED_MEMORY";

/// What [`keep_freed_memory`] did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FreedMemory {
    /// The trim threshold was raised to [`TRIM_THRESHOLD_BYTES`], and the mmap threshold to
    /// [`MMAP_THRESHOLD_BYTES`] unless the user set `MALLOC_MMAP_THRESHOLD_`.
    Kept,
    /// Left as it was: `RCO_KEEP_FREED_MEMORY=0`, or the user's `MALLOC_TRIM_THRESHOLD_`.
    LeftToTheUser,
    /// Not glibc, or glibc refused the setting.
    Unsupported,
}

/// Raises the C allocator's trim and mmap thresholds, unless the environment says otherwise.
/// Call it once at the start of a program, before threads start (glibc's settings are global).
pub fn keep_freed_memory() -> FreedMemory {
    let off = std::env::var(KEEP_FREED_MEMORY_ENV).is_ok_and(|v| v.trim() == "0");
    let done = if off || std::env::var_os("MALLOC_TRIM_THRESHOLD_").is_some() {
        FreedMemory::LeftToTheUser
    } else {
        match set_trim_threshold(TRIM_THRESHOLD_BYTES) {
            FreedMemory::Kept if std::env::var_os("MALLOC_MMAP_THRESHOLD_").is_none() => {
                set_mmap_threshold(MMAP_THRESHOLD_BYTES)
            }
            other => other,
        }
    };
    *SETTING.get_or_init(|| done)
}

/// What [`keep_freed_memory`] did in this process; `None` when it was not called (a library
/// user's program, the tests).
pub fn freed_memory_setting() -> Option<FreedMemory> {
    SETTING.get().copied()
}

static SETTING: std::sync::OnceLock<FreedMemory> = std::sync::OnceLock::new();

#[cfg(all(target_os = "linux", target_env = "gnu"))]
fn set_trim_threshold(bytes: i32) -> FreedMemory {
    set_malloc_parameter(libc::M_TRIM_THRESHOLD, bytes)
}

#[cfg(all(target_os = "linux", target_env = "gnu"))]
fn set_mmap_threshold(bytes: i32) -> FreedMemory {
    set_malloc_parameter(libc::M_MMAP_THRESHOLD, bytes)
}

/// Sets one of glibc's `mallopt` parameters.
#[cfg(all(target_os = "linux", target_env = "gnu"))]
fn set_malloc_parameter(parameter: libc::c_int, bytes: i32) -> FreedMemory {
    // SAFETY: `mallopt` only changes the allocator's parameters; it is safe to call at any
    // time, and returns 1 on success (0 for a value it refuses, such as an mmap threshold
    // over its limit).
    if unsafe { libc::mallopt(parameter, bytes) } == 1 {
        FreedMemory::Kept
    } else {
        FreedMemory::Unsupported
    }
}

#[cfg(not(all(target_os = "linux", target_env = "gnu")))]
fn set_trim_threshold(_bytes: i32) -> FreedMemory {
    FreedMemory::Unsupported
}

#[cfg(not(all(target_os = "linux", target_env = "gnu")))]
fn set_mmap_threshold(_bytes: i32) -> FreedMemory {
    FreedMemory::Unsupported
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    fn glibc_takes_both_thresholds() {
        type Setter = fn(i32) -> FreedMemory;
        let setters: [(Setter, i32); 2] = [
            (set_trim_threshold, TRIM_THRESHOLD_BYTES),
            (set_mmap_threshold, MMAP_THRESHOLD_BYTES),
        ];
        for (set, ours) in setters {
            assert_eq!(set(ours), FreedMemory::Kept);
            // Back to glibc's default, and up again.
            assert_eq!(set(128 * 1024), FreedMemory::Kept);
            assert_eq!(set(ours), FreedMemory::Kept);
        }
    }
}
