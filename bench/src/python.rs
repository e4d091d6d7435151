//! `geonav bench python`: env steps per second from Python, measured by the package itself.

/// `geonav bench python`: the Python package's own benchmark, run by the given interpreter.
pub fn python(python: &std::path::Path, steps: u64, num_envs: usize, suite: &str, json: bool) -> anyhow::Result<()> {
    use anyhow::Context;
    let out = std::process::Command::new(python)
        .args(["-m", "geonav.bench", "--region", suite, "--steps", &steps.to_string(), "--num-envs", &num_envs.to_string()])
        .output()
        .with_context(|| format!("running {}", python.display()))?;
    if !out.status.success() {
        anyhow::bail!(
            "{} -m geonav.bench failed (is the geonav package installed? pip install ./python): {}",
            python.display(),
            String::from_utf8_lossy(&out.stderr).trim()
        );
    }
    let text = String::from_utf8_lossy(&out.stdout);
    let result: serde_json::Value = serde_json::from_str(text.trim()).context("geonav.bench printed no JSON")?;
    if json {
        println!("{result}");
    } else {
        println!(
            "Python, suite {suite}: NavEnv {} steps/s (one step call per step); NavVectorEnv of {} envs {} steps/s",
            result["single_steps_per_s"], result["vector_num_envs"], result["vector_steps_per_s"]
        );
    }
    Ok(())
}

/// One training's times: the whole process's wall time and CPU time (user and system, all its
/// threads), and the training loop's wall time (`summary.json`).
#[derive(serde::Serialize)]
struct TrainTiming {
    process_s: f64,
    cpu_s: f64,
    loop_s: f64,
    /// The Python side's time in Python within the loop (`geonav.TrainResult.python_s`).
    #[serde(skip_serializing_if = "Option::is_none")]
    in_python_s: Option<f64>,
}

/// CPU time (user and system) of every child this process has waited for so far. A 2-core VM's
/// neighbours steal wall time; CPU time is what the process itself spent, so the difference of
/// two readings around one waited child is that child's cost with less of the machine's noise.
fn children_cpu_s() -> f64 {
    // SAFETY: getrusage writes one rusage struct into the given location.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    unsafe { libc::getrusage(libc::RUSAGE_CHILDREN, &mut usage) };
    let seconds = |t: libc::timeval| t.tv_sec as f64 + t.tv_usec as f64 * 1e-6;
    seconds(usage.ru_utime) + seconds(usage.ru_stime)
}

/// `geonav bench python-train`: `geonav train` and `geonav.train` on the same config, in ABBA
/// order over `pairs` pairs; prints both sides' median wall times and their ratio. The Python
/// side runs with `OPENBLAS_NUM_THREADS = blas_threads` (0: as the environment has it).
pub fn python_train(
    python: &std::path::Path,
    source: &geonav_common::config::ConfigSource,
    steps: u64,
    region: &str,
    pairs: usize,
    blas_threads: usize,
    json: bool,
) -> anyhow::Result<()> {
    use anyhow::Context;
    anyhow::ensure!(pairs > 0, "--pairs 0: nothing to time");
    source.load().context("the config to train with")?;
    let dir = tempfile::tempdir()?;
    let exe = std::env::current_exe()?;
    // The same config on both sides: every `--config` layer, then every `--set`.
    let mut config_args: Vec<std::ffi::OsString> = Vec::new();
    for f in &source.files {
        config_args.extend(["--config".into(), f.clone().into_os_string()]);
    }
    for s in &source.overrides {
        config_args.extend(["--set".into(), s.into()]);
    }
    let run = |python_side: bool, k: usize| -> anyhow::Result<TrainTiming> {
        let out = dir.path().join(format!("{}-{k}", if python_side { "python" } else { "cli" }));
        let mut cmd = if python_side {
            let mut c = std::process::Command::new(python);
            c.args(["-m", "geonav.bench", "--train", "--region", region, "--steps", &steps.to_string(), "--out"]).arg(&out);
            c.args(&config_args);
            if blas_threads > 0 {
                c.env("OPENBLAS_NUM_THREADS", blas_threads.to_string());
            }
            c
        } else {
            let mut c = std::process::Command::new(&exe);
            c.args(&config_args);
            c.args(["train", "--region", region, "--steps", &steps.to_string(), "--eval-tasks", "0", "--json", "--out"]).arg(&out);
            c
        };
        let (t, cpu_before) = (std::time::Instant::now(), children_cpu_s());
        let o = cmd.output().with_context(|| format!("running {cmd:?}"))?;
        let (process_s, cpu_s) = (t.elapsed().as_secs_f64(), children_cpu_s() - cpu_before);
        anyhow::ensure!(o.status.success(), "{cmd:?} failed: {}", String::from_utf8_lossy(&o.stderr).trim());
        let summary: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("summary.json"))?).context("summary.json")?;
        let in_python_s = if python_side {
            let printed: serde_json::Value = serde_json::from_slice(&o.stdout).context("geonav.bench --train printed no JSON")?;
            Some(printed["python_s"].as_f64().context("geonav.bench --train printed no python_s")?)
        } else {
            None
        };
        Ok(TrainTiming { process_s, cpu_s, loop_s: summary["wall_s"].as_f64().context("summary.json has no wall_s")?, in_python_s })
    };
    let (mut cli, mut py) = (Vec::new(), Vec::new());
    for k in 0..pairs {
        // ABBA: the CLI first in even pairs, Python first in odd ones.
        for python_side in [k % 2 == 1, k % 2 == 0] {
            let timing = run(python_side, k)?;
            if python_side { py.push(timing) } else { cli.push(timing) }
        }
    }
    let median = |xs: &[TrainTiming], f: fn(&TrainTiming) -> f64| {
        let mut v: Vec<f64> = xs.iter().map(f).collect();
        v.sort_by(f64::total_cmp);
        if v.len() % 2 == 1 { v[v.len() / 2] } else { (v[v.len() / 2 - 1] + v[v.len() / 2]) / 2.0 }
    };
    let (cli_p, py_p) = (median(&cli, |t| t.process_s), median(&py, |t| t.process_s));
    let (cli_l, py_l) = (median(&cli, |t| t.loop_s), median(&py, |t| t.loop_s));
    let (cli_c, py_c) = (median(&cli, |t| t.cpu_s), median(&py, |t| t.cpu_s));
    // The share of the Python side's loop spent in Python: measured inside the one process, so
    // free of the run-to-run spread that the comparison of two processes carries.
    let in_python = median(&py, |t| t.in_python_s.unwrap_or(0.0) / t.loop_s);
    let result = serde_json::json!({
        "region": region, "steps": steps, "pairs": pairs, "blas_threads": blas_threads,
        "cli_process_s": cli_p, "python_process_s": py_p, "process_overhead": py_p / cli_p - 1.0,
        "cli_loop_s": cli_l, "python_loop_s": py_l, "loop_overhead": py_l / cli_l - 1.0,
        "cli_cpu_s": cli_c, "python_cpu_s": py_c, "cpu_overhead": py_c / cli_c - 1.0,
        "in_python_share": in_python,
        "cli": cli, "python": py,
    });
    if json {
        println!("{result}");
    } else {
        println!(
            "{steps}-step training in region {region}, median of {pairs}: geonav train {cli_p:.1} s (loop {cli_l:.1} s, CPU {cli_c:.1} s), geonav.train {py_p:.1} s (loop {py_l:.1} s, CPU {py_c:.1} s): Python adds {:+.1}% to the process, {:+.1}% to the loop, {:+.1}% to the CPU time; the loop spent {:.3}% of its time in Python",
            100.0 * (py_p / cli_p - 1.0),
            100.0 * (py_l / cli_l - 1.0),
            100.0 * (py_c / cli_c - 1.0),
            100.0 * in_python
        );
    }
    Ok(())
}
