//! Memory and CPU of a process, from Linux's /proc (for the load and soak tests).

/// Linux's USER_HZ: /proc times are in 1/100 s on every common configuration.
pub const TICKS_PER_SECOND: f64 = 100.0;

/// (VmRSS in kB, utime + stime in clock ticks) of a process.
pub fn proc_usage(dir: &str) -> Option<(u64, u64)> {
    let status = std::fs::read_to_string(format!("{dir}/status")).ok()?;
    let rss = status
        .lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))?
        .split_whitespace()
        .next()?
        .parse()
        .ok()?;
    let stat = std::fs::read_to_string(format!("{dir}/stat")).ok()?;
    // Fields after the command name (which may contain spaces) start at field 3.
    let fields: Vec<&str> = stat.rsplit_once(')')?.1.split_whitespace().collect();
    let ticks = fields.get(11)?.parse::<u64>().ok()? + fields.get(12)?.parse::<u64>().ok()?;
    Some((rss, ticks))
}
