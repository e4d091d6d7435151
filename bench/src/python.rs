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
