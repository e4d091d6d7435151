//! `geonav export`: a policy in PyTorch's layout, with the settings needed to use it.

use clap::Args;
use std::path::PathBuf;

use anyhow::Context;
use geonav_common::nn::network_file::load_policy;
use geonav_common::nn::torch_layout::{TorchPolicyMeta, write_torch_policy};

use crate::cli::GlobalArgs;

/// Formats `geonav export` writes.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum ExportFormat {
    /// safetensors in PyTorch's layout (docs/python.md#exported-policies).
    Torch,
}

#[derive(Args, Debug)]
pub struct ExportArgs {
    /// The policy: a checkpoint, a run or checkpoint directory (its newest usable checkpoint),
    /// or a policy file.
    #[arg(long)]
    pub policy: PathBuf,
    #[arg(long, value_enum, default_value = "torch")]
    pub format: ExportFormat,
    /// The file to write.
    #[arg(long)]
    pub out: PathBuf,
}

pub fn run(global: &GlobalArgs, args: ExportArgs) -> anyhow::Result<()> {
    let config = global.config()?;
    let (net, from) = load_policy(&args.policy)?;
    let want = geonav_common::observation::ObservationEncoder::new(&config.observation, config.motion.max_step_km).dim();
    if net.shape.obs_dim != want {
        anyhow::bail!(
            "policy {} observes {} values, the configured observation has {want}: pass the --config it was trained with",
            from.display(),
            net.shape.obs_dim
        );
    }
    match args.format {
        ExportFormat::Torch => {
            let meta = TorchPolicyMeta::new(net.shape, &config.observation, &config.motion);
            write_torch_policy(&args.out, &net, &meta).with_context(|| format!("exporting {}", from.display()))?;
        }
    }
    println!("wrote {} (from {}, format {:?})", args.out.display(), from.display(), args.format);
    Ok(())
}
