//! Interrupts and output folders: SIGINT, SIGTERM and SIGHUP leave every output folder as
//! it was before the run, or hold the run's complete outputs — never a mix, never a
//! temporary file.
//!
//! [`install`] (called once by the command line, before any work) sets a handler for the
//! three signals:
//!
//! - **Outside a write section** the handler ends the process at once with
//!   `_exit(128 + signal)` (130 for SIGINT, 143 for SIGTERM, 129 for SIGHUP). Nothing is
//!   half-written then: every output is rendered in memory before its section starts.
//! - **Inside a write section** — while any thread holds a [`WriteSection`]: the
//!   temporary files of an output folder being written, checked and renamed into place
//!   ([`crate::report::outputs::write_outputs`]), or one file written through a temporary
//!   name ([`crate::doc::common::write_atomic`]) — the signal is *deferred*: the section
//!   runs to its end (every file renamed into place, or on an error its temporary files
//!   removed) and the last thread to leave a section exits with `128 + signal`. A global
//!   counter holds the threads in a section (`batch` writes job folders from several
//!   worker threads at once); a thread that would enter a new section after a deferred
//!   signal does not start it and waits for that exit. Sections nest within a thread.
//!
//! The handler is async-signal-safe: it touches two atomics and calls `_exit`, nothing
//! else. It is installed with `SA_RESTART`, so file system calls of a section in progress
//! resume instead of failing with `EINTR`.
//!
//! SIGKILL cannot be caught. Killed in a section it leaves temporary names
//! (`.NAME.clampwise-tmp`, see [`crate::report::outputs::TEMP_SUFFIX`]) beside the earlier
//! run's outputs; the next run into the folder removes them. Only a SIGKILL in the few
//! `rename` calls at the very end of a section can leave a folder part old, part new.
//!
//! Without [`install`] (the library used from another program) the signals keep the
//! default action of that program, and [`WriteSection`] only counts.
//!
//! For tests, `CLAMPWISE_TEST_WRITE_PAUSE_MS` ([`WRITE_PAUSE_ENV`]) makes each temporary
//! file of an output folder take that many extra milliseconds, widening the section so a
//! test can interrupt a run inside it.

use std::cell::Cell;
use std::sync::atomic::{AtomicI32, AtomicUsize, Ordering};

/// Threads inside a [`WriteSection`] (each counted once, however deeply it nests).
static IN_SECTION: AtomicUsize = AtomicUsize::new(0);
/// The signal received inside a section, 0 for none.
static PENDING: AtomicI32 = AtomicI32::new(0);

thread_local! {
    /// How deeply this thread nests write sections.
    static DEPTH: Cell<usize> = const { Cell::new(0) };
}

/// The signals whose arrival is deferred to the end of a write section.
#[cfg(unix)]
pub const SIGNALS: [i32; 3] = [libc::SIGINT, libc::SIGTERM, libc::SIGHUP];

/// Environment variable (milliseconds) that slows every temporary file of an output
/// folder, for tests that interrupt a run inside its write section.
pub const WRITE_PAUSE_ENV: &str = "CLAMPWISE_TEST_WRITE_PAUSE_MS";

/// Ends the process with `128 + sig`, async-signal-safe.
fn exit_for(sig: i32) -> ! {
    #[cfg(unix)]
    // SAFETY: `_exit` is async-signal-safe and never returns.
    unsafe {
        libc::_exit(128 + sig)
    }
    #[cfg(not(unix))]
    std::process::exit(128 + sig)
}

#[cfg(unix)]
extern "C" fn on_signal(sig: libc::c_int) {
    PENDING.store(sig, Ordering::SeqCst);
    if IN_SECTION.load(Ordering::SeqCst) == 0 {
        exit_for(sig);
    }
    // Deferred: the last thread to leave its section exits.
}

/// Installs the handler for SIGINT, SIGTERM and SIGHUP (see the module documentation).
/// Call once, early, from the program's `main`; a no-op where signals do not exist.
pub fn install() -> std::io::Result<()> {
    #[cfg(unix)]
    for sig in SIGNALS {
        // SAFETY: an all-zero sigaction is a valid start; the handler only touches atomics
        // and calls `_exit`, which is async-signal-safe.
        unsafe {
            let mut sa: libc::sigaction = std::mem::zeroed();
            sa.sa_sigaction = on_signal as extern "C" fn(libc::c_int) as libc::sighandler_t;
            sa.sa_flags = libc::SA_RESTART;
            libc::sigemptyset(&mut sa.sa_mask);
            if libc::sigaction(sig, &sa, std::ptr::null_mut()) != 0 {
                return Err(std::io::Error::last_os_error());
            }
        }
    }
    Ok(())
}

/// While alive, a SIGINT/SIGTERM/SIGHUP is deferred until every thread has left its
/// section (see the module documentation). Hold one from before the first temporary file
/// of a group of outputs until the last is renamed into place or removed.
#[derive(Debug)]
#[must_use = "the section ends when the guard is dropped"]
pub struct WriteSection {
    _not_send: std::marker::PhantomData<*const ()>,
}

impl WriteSection {
    /// Enters a write section. When a signal is already pending (another thread's section
    /// deferred it), this thread's outermost section does not start: it waits for the exit
    /// that the last section to end makes.
    pub fn enter() -> WriteSection {
        let depth = DEPTH.with(|d| {
            let v = d.get();
            d.set(v + 1);
            v
        });
        if depth == 0 {
            IN_SECTION.fetch_add(1, Ordering::SeqCst);
            if PENDING.load(Ordering::SeqCst) != 0 {
                leave_outermost();
                loop {
                    std::thread::park_timeout(std::time::Duration::from_millis(50));
                }
            }
        }
        WriteSection {
            _not_send: std::marker::PhantomData,
        }
    }

    /// True when a signal arrived during a section and the process ends when the sections
    /// in progress do.
    pub fn interrupted() -> bool {
        PENDING.load(Ordering::SeqCst) != 0
    }
}

/// This thread leaves its outermost section; the last thread out carries out a deferred
/// signal.
fn leave_outermost() {
    if IN_SECTION.fetch_sub(1, Ordering::SeqCst) == 1 {
        let sig = PENDING.load(Ordering::SeqCst);
        if sig != 0 {
            exit_for(sig);
        }
    }
}

impl Drop for WriteSection {
    fn drop(&mut self) {
        let depth = DEPTH.with(|d| {
            let v = d.get().saturating_sub(1);
            d.set(v);
            v
        });
        if depth == 0 {
            leave_outermost();
        }
    }
}

/// The pause of [`WRITE_PAUSE_ENV`] after a temporary file (tests only; none when unset).
pub fn test_write_pause() {
    if let Some(ms) = std::env::var(WRITE_PAUSE_ENV)
        .ok()
        .and_then(|v| v.parse::<u64>().ok())
    {
        std::thread::sleep(std::time::Duration::from_millis(ms.min(10_000)));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn depth() -> usize {
        DEPTH.with(Cell::get)
    }

    #[test]
    fn sections_nest_within_a_thread_and_count_it_once() {
        // Other tests write files (sections) in parallel: only lower bounds on the count.
        assert_eq!(depth(), 0);
        {
            let _a = WriteSection::enter();
            assert_eq!(depth(), 1);
            assert!(IN_SECTION.load(Ordering::SeqCst) >= 1);
            {
                let _b = WriteSection::enter();
                assert_eq!(depth(), 2);
            }
            assert_eq!(depth(), 1);
            let (inner, other) = std::thread::spawn(|| {
                let _c = WriteSection::enter();
                (depth(), IN_SECTION.load(Ordering::SeqCst))
            })
            .join()
            .unwrap();
            assert_eq!(inner, 1, "a new thread starts at depth 0");
            assert!(other >= 2, "this thread and the other are both counted");
        }
        assert_eq!(depth(), 0);
        assert!(!WriteSection::interrupted());
    }
}
