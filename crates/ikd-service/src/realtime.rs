//! Real-time settings of the serving thread: a SCHED_FIFO priority, a CPU of its own, and
//! memory locked in RAM. Under the default scheduler a busy server and its clients take turns
//! with everything else on the machine in time slices of milliseconds, which is what makes a
//! 1 kHz step miss its deadline; a SCHED_FIFO thread preempts every normal task at once.
//!
//! Linux throttles real-time tasks that run more than `sched_rt_runtime_us` of every
//! `sched_rt_period_us` (95 % by default): a real-time server must sleep between requests
//! (short poll windows), not spin, or it is stalled for the rest of each second.

use std::fmt::Write;
use std::io;

/// What to ask of the OS for the serving thread (the default asks nothing).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Realtime {
    /// SCHED_FIFO priority (1..=99 on Linux); `None` keeps the normal scheduler.
    pub priority: Option<u8>,
    /// The only CPU the serving thread may run on.
    pub cpu: Option<usize>,
    /// Lock every current and future page of the process in RAM (`mlockall`), so that no
    /// step waits for a page to be read back or faulted in.
    pub lock_memory: bool,
}

/// Why a real-time setting could not be applied.
#[derive(Debug, thiserror::Error)]
pub enum RealtimeError {
    #[error("real-time priority {priority} is outside SCHED_FIFO's {min}..={max}")]
    Priority { priority: u8, min: i32, max: i32 },
    #[error("cpu {cpu} is not one this process may run on (allowed: {allowed})")]
    NoSuchCpu { cpu: usize, allowed: String },
    #[error("{what} was refused ({error}){}", hint(*.what, .error))]
    Refused { what: Setting, error: io::Error },
}

/// The setting the OS refused, and what would let it through.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Setting {
    Priority(u8),
    Cpu(usize),
    LockMemory,
}

impl std::fmt::Display for Setting {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Setting::Priority(p) => write!(f, "SCHED_FIFO priority {p}"),
            Setting::Cpu(cpu) => write!(f, "pinning to cpu {cpu}"),
            Setting::LockMemory => f.write_str("locking memory (mlockall)"),
        }
    }
}

/// What to do about a refusal, for the errors that have a remedy.
fn hint(what: Setting, error: &io::Error) -> &'static str {
    match (what, error.raw_os_error()) {
        (Setting::Priority(_), Some(libc::EPERM)) => {
            "; run as root, grant CAP_SYS_NICE (setcap cap_sys_nice+ep ikd) or raise the rtprio \
             limit (ulimit -r, /etc/security/limits.conf)"
        }
        (Setting::LockMemory, Some(libc::EPERM | libc::ENOMEM)) => {
            "; run as root, grant CAP_IPC_LOCK or raise the memlock limit (ulimit -l)"
        }
        _ => "",
    }
}

impl Realtime {
    /// Whether any setting is asked for.
    pub fn is_set(&self) -> bool {
        *self != Realtime::default()
    }

    /// Applies every setting to the calling thread (memory locking to the whole process): first
    /// the CPU, so the thread never runs with real-time priority elsewhere, then the memory,
    /// then the priority. Values are checked before anything changes.
    pub fn apply(&self) -> Result<(), RealtimeError> {
        if let Some(priority) = self.priority {
            check_priority(priority)?;
        }
        if let Some(cpu) = self.cpu {
            pin(cpu)?;
        }
        if self.lock_memory {
            // SAFETY: mlockall takes flags only.
            let rc = unsafe { libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) };
            refused(rc, Setting::LockMemory)?;
        }
        if let Some(priority) = self.priority {
            let param = libc::sched_param {
                sched_priority: i32::from(priority),
            };
            // SAFETY: a valid sched_param; pid 0 is the calling thread on Linux.
            let rc = unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &param) };
            refused(rc, Setting::Priority(priority))?;
        }
        Ok(())
    }
}

/// A failed call (`rc` < 0) as the refusal of `what`, with errno's reason.
fn refused(rc: i32, what: Setting) -> Result<(), RealtimeError> {
    if rc < 0 {
        return Err(RealtimeError::Refused {
            what,
            error: io::Error::last_os_error(),
        });
    }
    Ok(())
}

fn check_priority(priority: u8) -> Result<(), RealtimeError> {
    // SAFETY: both take a policy constant only.
    let (min, max) = unsafe {
        (
            libc::sched_get_priority_min(libc::SCHED_FIFO),
            libc::sched_get_priority_max(libc::SCHED_FIFO),
        )
    };
    if !(min..=max).contains(&i32::from(priority)) {
        return Err(RealtimeError::Priority { priority, min, max });
    }
    Ok(())
}

/// The scheduling of a thread before [`Realtime::apply`] changed it: the normal scheduler and
/// the CPUs it could run on. A thread started by the serving thread inherits its SCHED_FIFO
/// priority and CPU; the control thread goes back to this.
#[derive(Clone, Copy)]
pub struct Scheduling {
    cpus: Option<libc::cpu_set_t>,
    normal: bool,
}

impl Scheduling {
    /// The calling thread's CPUs now, to be restored where `realtime` changes them.
    pub fn before(realtime: &Realtime) -> Option<Self> {
        if realtime.priority.is_none() && realtime.cpu.is_none() {
            return None;
        }
        let cpus = realtime.cpu.and_then(|_| {
            // SAFETY: cpu_set_t is plain bits; zeroed is the empty set.
            let mut set: libc::cpu_set_t = unsafe { std::mem::zeroed() };
            let size = std::mem::size_of::<libc::cpu_set_t>();
            // SAFETY: a valid set of `size` bytes; pid 0 is the calling thread.
            let rc = unsafe { libc::sched_getaffinity(0, size, &mut set) };
            (rc == 0).then_some(set)
        });
        Some(Self {
            cpus,
            normal: realtime.priority.is_some(),
        })
    }

    /// Puts the calling thread back on the normal scheduler and its former CPUs (a refusal
    /// is logged).
    pub fn restore(&self) {
        if self.normal {
            let param = libc::sched_param { sched_priority: 0 };
            // SAFETY: a valid sched_param; pid 0 is the calling thread on Linux.
            let rc = unsafe { libc::sched_setscheduler(0, libc::SCHED_OTHER, &param) };
            if rc < 0 {
                tracing::warn!(
                    error = %io::Error::last_os_error(),
                    "the control thread keeps the serving thread's real-time priority"
                );
            }
        }
        if let Some(set) = &self.cpus {
            let size = std::mem::size_of::<libc::cpu_set_t>();
            // SAFETY: a valid set of `size` bytes; pid 0 is the calling thread.
            let rc = unsafe { libc::sched_setaffinity(0, size, set) };
            if rc < 0 {
                tracing::warn!(
                    error = %io::Error::last_os_error(),
                    "the control thread stays on the serving thread's cpu"
                );
            }
        }
    }
}

/// Sets the calling thread's nice value (Linux: per thread), e.g. to let a busy CPU go to
/// other threads first.
pub fn set_thread_nice(nice: i32) -> io::Result<()> {
    // SAFETY: gettid takes no arguments; setpriority with PRIO_PROCESS and a thread id changes
    // only that thread's nice value on Linux, and a refusal leaves it as it was.
    let rc = unsafe {
        let tid = libc::syscall(libc::SYS_gettid) as libc::id_t;
        libc::setpriority(libc::PRIO_PROCESS, tid, nice)
    };
    if rc < 0 {
        Err(io::Error::last_os_error())
    } else {
        Ok(())
    }
}

/// Restricts the calling thread to `cpu`, which must be one the process may use.
fn pin(cpu: usize) -> Result<(), RealtimeError> {
    // SAFETY: cpu_set_t is plain bits; zeroed is the empty set.
    let mut set: libc::cpu_set_t = unsafe { std::mem::zeroed() };
    let size = std::mem::size_of::<libc::cpu_set_t>();
    // SAFETY: a valid set of `size` bytes; pid 0 is the calling thread.
    let rc = unsafe { libc::sched_getaffinity(0, size, &mut set) };
    refused(rc, Setting::Cpu(cpu))?;
    let max = 8 * size;
    // SAFETY: CPU_ISSET reads the set, within its size as checked first.
    let allowed: Vec<usize> = (0..max)
        .filter(|&c| unsafe { libc::CPU_ISSET(c, &set) })
        .collect();
    if !allowed.contains(&cpu) {
        return Err(RealtimeError::NoSuchCpu {
            cpu,
            allowed: cpu_list(&allowed),
        });
    }
    // SAFETY: as above; `cpu` is below the set's size (it is in `allowed`).
    unsafe {
        libc::CPU_ZERO(&mut set);
        libc::CPU_SET(cpu, &mut set);
    }
    // SAFETY: a valid set of `size` bytes; pid 0 is the calling thread.
    let rc = unsafe { libc::sched_setaffinity(0, size, &set) };
    refused(rc, Setting::Cpu(cpu))
}

/// Ascending CPU numbers as ranges, `0-3,6` (the form of `Cpus_allowed_list`).
fn cpu_list(cpus: &[usize]) -> String {
    let mut out = String::new();
    let mut i = 0;
    while i < cpus.len() {
        let mut j = i;
        while j + 1 < cpus.len() && cpus[j + 1] == cpus[j] + 1 {
            j += 1;
        }
        let sep = if out.is_empty() { "" } else { "," };
        let _ = if j > i {
            write!(out, "{sep}{}-{}", cpus[i], cpus[j])
        } else {
            write!(out, "{sep}{}", cpus[i])
        };
        i = j + 1;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cpu_lists_are_ranges() {
        assert_eq!(cpu_list(&[0, 1, 2, 3, 6]), "0-3,6");
        assert_eq!(cpu_list(&[1]), "1");
        assert_eq!(cpu_list(&[0, 2, 3]), "0,2-3");
    }

    #[test]
    fn bad_values_are_refused_before_anything_changes() {
        let zero = Realtime {
            priority: Some(0),
            cpu: Some(0),
            ..Realtime::default()
        };
        let e = zero.apply().unwrap_err().to_string();
        assert_eq!(e, "real-time priority 0 is outside SCHED_FIFO's 1..=99");
        let e = Realtime {
            cpu: Some(100_000),
            ..Realtime::default()
        }
        .apply()
        .unwrap_err()
        .to_string();
        assert!(e.starts_with("cpu 100000 is not one this process may run on (allowed: 0"));
    }

    #[test]
    fn a_refused_priority_says_what_to_do() {
        let e = RealtimeError::Refused {
            what: Setting::Priority(10),
            error: io::Error::from_raw_os_error(libc::EPERM),
        };
        let text = e.to_string();
        assert!(text.starts_with("SCHED_FIFO priority 10 was refused (Operation not permitted"));
        assert!(text.contains("CAP_SYS_NICE"), "{text}");
    }
}
