//! Long runs (`udq track --run-time`): ten simulated minutes of both controllers on Baxter,
//! the paper's turn repeated back and forth, complete with every pose a unit dual
//! quaternion to 1e-12, bounded tracking error, the time per simulated second printed,
//! every tick in the CSV log, and memory that does not grow with the run.

mod common;

use std::process::Command;

struct Run {
    stderr: String,
    table: serde_json::Value,
    peak_mb: f64,
}

fn track(run_time: &str, dir: &std::path::Path) -> Run {
    let o = Command::new(env!("CARGO_BIN_EXE_udq"))
        // one glibc arena: a peak that does not depend on how the column threads interleave
        .env("MALLOC_ARENA_MAX", "1")
        .args(["track", "--run-time", run_time, "--no-plots"])
        .args(["--columns", "coupled,decoupled_same", "--out"])
        .arg(dir)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr).to_string();
    assert!(o.status.success(), "{stderr}");
    let table =
        serde_json::from_str(&std::fs::read_to_string(dir.join("table.json")).unwrap()).unwrap();
    let peak_mb = stderr
        .lines()
        .find_map(|l| l.trim().strip_prefix("peak memory "))
        .and_then(|l| l.trim_end_matches(" MB").parse().ok())
        .expect("peak memory printed (Linux)");
    Run {
        stderr,
        table,
        peak_mb,
    }
}

#[test]
fn ten_minutes_of_both_controllers_stay_unit_bounded_and_flat_in_memory() {
    let base = std::env::temp_dir().join(format!("udq-long-run-{}", std::process::id()));
    let (short_dir, long_dir) = (base.join("short"), base.join("long"));
    let short = track("100", &short_dir);
    let long = track("600", &long_dir);
    assert!(
        long.stderr.contains("T = 20 s, back and forth for 600 s"),
        "{}",
        long.stderr
    );
    for key in ["coupled", "decoupled_same"] {
        let s = &long.table[key];
        let norm = s["max_pose_norm_err"].as_f64().unwrap();
        assert!(norm < 1e-12, "{key}: | |x x*| - 1 | = {norm:e}");
        // the error of the whole ten minutes is no worse than that of the paper's 20 s
        // (which the controller reaches in its first leg)
        let (pos, orient) = (
            s["max_pos_m"].as_f64().unwrap(),
            s["max_orient_rad"].as_f64().unwrap(),
        );
        assert!(pos < 0.03 && orient < 0.15, "{key}: {pos} m, {orient} rad");
        let rmse = s["rmse_orient_rad"].as_f64().unwrap();
        let short_rmse = short.table[key]["rmse_orient_rad"].as_f64().unwrap();
        assert!(
            (rmse - short_rmse).abs() < 0.1 * short_rmse,
            "{key}: RMSE {rmse} over 600 s vs {short_rmse} over 100 s"
        );
        // the time per simulated second is printed
        assert!(
            long.stderr
                .lines()
                .any(|l| l.contains(&format!("{key}: 600 s simulated in"))
                    && l.contains("ms per simulated second")),
            "{}",
            long.stderr
        );
        // every tick is in the CSV log, written as the run went
        let csv = std::fs::File::open(long_dir.join(format!("{key}.csv"))).unwrap();
        let lines = std::io::BufRead::lines(std::io::BufReader::new(csv)).count();
        assert_eq!(lines, 1 + 600 * 200 + 1);
    }
    // six times the ticks, bounded memory: the rows kept in memory are bounded and the
    // statistics are accumulated. Keeping every row would add about 2 x 100 000 x 360 B
    // = 72 MB for the extra 500 s (before the bound, 300 s peaked at 116 MB). What is left
    // levels off: with one malloc arena (set in `track`, as the peak otherwise moves by
    // 15 MB between identical runs with the timing of the two column threads) it was 30,
    // 43, 49, 52 and 54 MB for 100, 300, 600, 1200 and 2400 s. The short run's peak
    // moves too: 19 MB beside the rest of the test suite on a Zen 5 VM (the long run 51),
    // so the bound sits midway between that growth (20-32 MB) and the 72 MB of keeping
    // the rows.
    assert!(
        long.peak_mb < short.peak_mb + 45.0,
        "peak memory {} MB for 600 s vs {} MB for 100 s",
        long.peak_mb,
        short.peak_mb
    );
    std::fs::remove_dir_all(&base).ok();
}
