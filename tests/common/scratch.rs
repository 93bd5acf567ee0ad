//! A test binary's scratch directory under the system's temporary one: removed when the binary
//! exits, and the ones binaries of the same name left behind (killed, or run before they cleaned
//! up) removed when it is first made. Without this every test run left ~0.5 GB in /tmp.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

static DIR: OnceLock<PathBuf> = OnceLock::new();

/// `gdamp-NAME-PID` in the temporary directory, made on the first call.
pub fn scratch_dir(name: &str) -> PathBuf {
    DIR.get_or_init(|| {
        let prefix = format!("gdamp-{name}-");
        let tmp = std::env::temp_dir();
        remove_left_behind(&tmp, &prefix);
        let dir = tmp.join(format!("{prefix}{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        extern "C" {
            fn atexit(handler: extern "C" fn()) -> std::os::raw::c_int;
        }
        // SAFETY: the C library's atexit, given a handler that only removes a directory
        unsafe { atexit(remove_at_exit) };
        dir
    })
    .clone()
}

extern "C" fn remove_at_exit() {
    if let Some(dir) = DIR.get() {
        let _ = std::fs::remove_dir_all(dir);
    }
}

/// Removes the `PREFIX<pid>` directories in `tmp` whose process is gone (where /proc says).
fn remove_left_behind(tmp: &Path, prefix: &str) {
    let (Ok(entries), true) = (std::fs::read_dir(tmp), Path::new("/proc/self").exists()) else {
        return;
    };
    for entry in entries.flatten() {
        let name = entry.file_name();
        let pid = name
            .to_str()
            .and_then(|n| n.strip_prefix(prefix)?.parse::<u32>().ok());
        if let Some(pid) = pid {
            if pid != std::process::id() && !Path::new(&format!("/proc/{pid}")).exists() {
                let _ = std::fs::remove_dir_all(entry.path());
            }
        }
    }
}
