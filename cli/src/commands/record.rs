//! `pfc record`: the run's traces into Rerun, saved (`--rrd FILE`) or live (`--viewer [URL]`,
//! `--spawn`). See [`crate::record`] for what a recording holds.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::Context;

use crate::args::{block_on, NetArgs};
use crate::record::{Bridge, RecordOptions, Sink, DEFAULT_CONNECT_URL};

/// Arguments of `pfc record`.
#[derive(clap::Args, Debug)]
#[command(group(clap::ArgGroup::new("sink").required(true).args(["rrd", "viewer", "spawn"])))]
pub struct RecordArgs {
    /// Save the recording to this `.rrd` file (open it with `rerun FILE`).
    #[arg(long)]
    pub rrd: Option<PathBuf>,
    /// Stream live to a running viewer (`rerun`), at its default URL or this one. (`--connect`
    /// names the Zenoh endpoints, as in every network command.)
    #[arg(long, value_name = "URL", num_args = 0..=1, default_missing_value = DEFAULT_CONNECT_URL)]
    pub viewer: Option<String>,
    /// Start a viewer (the `rerun` binary on PATH, from `pip install rerun-sdk==0.36.3`) and
    /// stream to it.
    #[arg(long)]
    pub spawn: bool,
    /// Stop after this many seconds (default: until Ctrl-C, or --idle).
    #[arg(long)]
    pub duration: Option<f64>,
    /// Stop once nothing has come for this many seconds after the first message.
    #[arg(long)]
    pub idle: Option<f64>,
    /// Draw this robot (`coman23` or a URDF path) instead of the one the sim's scene names.
    #[arg(long = "draw-robot", value_name = "ROBOT")]
    pub draw_robot: Option<String>,
    /// Robot poses per second of sim time (0: every trace).
    #[arg(long, default_value_t = 100.0)]
    pub pose_hz: f64,
    /// Length of the force arrows, m per N.
    #[arg(long, default_value_t = 0.004)]
    pub force_scale: f64,
    /// How to reach the sim and the service.
    #[command(flatten)]
    pub net: NetArgs,
}

/// Runs `pfc record`.
pub fn run(args: RecordArgs) -> anyhow::Result<()> {
    let config = args.net.client_config()?;
    for (name, x) in [("--duration", args.duration), ("--idle", args.idle)] {
        if let Some(x) = x {
            anyhow::ensure!(x.is_finite() && x > 0.0, "{name} must be positive");
        }
    }
    anyhow::ensure!(
        args.pose_hz.is_finite() && args.pose_hz >= 0.0,
        "--pose-hz must be 0 or positive"
    );
    anyhow::ensure!(
        args.force_scale.is_finite() && args.force_scale > 0.0,
        "--force-scale must be positive"
    );
    let sink = match (&args.rrd, &args.viewer, args.spawn) {
        (Some(path), None, false) => Sink::Rrd(path.clone()),
        (None, Some(url), false) => Sink::Connect(url.clone()),
        (None, None, true) => Sink::Spawn,
        _ => anyhow::bail!("give one of --rrd FILE, --viewer [URL], --spawn"),
    };
    let what = match &sink {
        Sink::Rrd(p) => format!("to {}", p.display()),
        Sink::Connect(u) => format!("live to {u}"),
        _ => "live to a new viewer".into(),
    };
    let opts = RecordOptions {
        robot: args.draw_robot.clone(),
        pose_hz: args.pose_hz,
        force_scale: args.force_scale,
        ..RecordOptions::default()
    };
    block_on(async move {
        let session = zenoh::open(config.zenoh.build()?)
            .await
            .map_err(|e| anyhow::anyhow!("opening the Zenoh session: {e}"))?;
        let bridge = Bridge::start(&session, &config.keys, sink, opts)
            .await
            .context("starting the recording")?;
        eprintln!(
            "recording {}/{{scene,trace,diagnostics,events}} {what} (Ctrl-C to stop)",
            config.keys.prefix()
        );
        let progress = bridge.progress();
        let started = Instant::now();
        let (mut last_count, mut last_change) = (0u64, Instant::now());
        loop {
            tokio::select! {
                _ = tokio::signal::ctrl_c() => break,
                _ = tokio::time::sleep(Duration::from_millis(100)) => {}
            }
            let n = progress.received();
            if n != last_count {
                (last_count, last_change) = (n, Instant::now());
            }
            if args
                .duration
                .is_some_and(|d| started.elapsed().as_secs_f64() >= d)
            {
                break;
            }
            if args
                .idle
                .is_some_and(|d| n > 0 && last_change.elapsed().as_secs_f64() >= d)
            {
                break;
            }
        }
        let summary = bridge.finish().await?;
        let _ = session.close().await;
        eprintln!(
            "recorded {} messages ({} scenes, {} traces, {} diagnostics, {} events) up to t = {:.3} s; {} malformed, {} not drawable",
            summary.messages(),
            summary.scenes,
            summary.traces,
            summary.diagnostics,
            summary.events,
            summary.last_t.unwrap_or(0.0),
            summary.malformed,
            summary.invalid
        );
        anyhow::Ok(())
    })?
}
