//! What machine a measurement ran on, for benchmark reports and logs.

/// The CPU's model name and the number of logical CPUs (from /proc/cpuinfo; "unknown CPU"
/// where it cannot be read).
pub fn cpu_description() -> String {
    let info = std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
    let model = info.lines().find_map(|l| l.strip_prefix("model name").and_then(|r| r.split_once(':')).map(|(_, m)| m.trim().to_string()));
    let cpus = info.lines().filter(|l| l.starts_with("processor")).count();
    format!("{}, {} logical CPUs", model.unwrap_or_else(|| "unknown CPU".into()), cpus)
}

/// The host's name (from /proc/sys/kernel/hostname or /etc/hostname; "localhost" where
/// neither can be read).
pub fn hostname() -> String {
    ["/proc/sys/kernel/hostname", "/etc/hostname"]
        .iter()
        .find_map(|p| std::fs::read_to_string(p).ok().map(|s| s.trim().to_string()).filter(|s| !s.is_empty()))
        .unwrap_or_else(|| "localhost".into())
}
