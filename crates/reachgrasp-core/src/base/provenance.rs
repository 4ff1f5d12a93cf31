//! Where and when a result was made, for benchmark reports, logs and baselines: the machine,
//! the date, the master seed an experiment file names.

use std::path::Path;

use serde::Deserialize;

use super::{parse_toml, InputError};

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

/// The master seed an experiment file names.
pub fn experiment_seed(path: &Path, source: &str) -> Result<u64, InputError> {
    #[derive(Deserialize)]
    struct Head {
        study: Seed,
    }
    #[derive(Deserialize)]
    struct Seed {
        master_seed: u64,
    }
    Ok(parse_toml::<Head>(path, source)?.study.master_seed)
}

/// `YYYY-MM-DD` of a time, UTC (the civil-from-days algorithm of H. Hinnant).
pub fn utc_date(t: std::time::SystemTime) -> String {
    let days = t.duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_secs() / 86_400) as i64;
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!("{y:04}-{m:02}-{d:02}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn utc_date_of_known_days() {
        let at = |s: u64| utc_date(std::time::UNIX_EPOCH + std::time::Duration::from_secs(s));
        assert_eq!(at(0), "1970-01-01");
        assert_eq!(at(951_782_400), "2000-02-29");
        assert_eq!(at(1_797_379_200), "2026-12-16");
    }

    #[test]
    fn the_master_seed_of_an_experiment_text() {
        let p = Path::new("e.toml");
        assert_eq!(experiment_seed(p, "[study]\nname = \"s\"\nmaster_seed = 7\n").unwrap(), 7);
        assert!(experiment_seed(p, "[study]\nname = \"s\"\n").is_err());
    }
}
