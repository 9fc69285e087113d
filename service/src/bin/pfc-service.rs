//! `pfc-service`: the partial force controller served over Zenoh. Parses its arguments into a
//! [`NodeConfig`] and calls [`node::run`]; see `pfc_service::node` for the keys and behaviour.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

use anyhow::Context;
use clap::Parser;
use pfc_net::{DefaultEndpoint, ZenohArgs, ZenohCli, DEFAULT_ENDPOINT};
use pfc_proto::config::StackConfig;
use pfc_proto::keys::Keys;
use pfc_realtime::RealTimeCli;
use pfc_service::node::{self, CoreSettings, NodeConfig};

/// The partial force controller (Del Prete et al., eq. 2) served over Zenoh.
#[derive(Parser, Debug)]
#[command(name = "pfc-service", version)]
struct Args {
    /// `coman23` (built in) or a URDF file (a free-flyer is added at its root).
    #[arg(long, default_value = "coman23")]
    robot: String,
    /// The initial stack (JSON `StackConfig`); default: both soles supporting, COM xy, posture.
    #[arg(long)]
    stack: Option<PathBuf>,
    /// Key prefix; default `pfc/<robot name>`.
    #[arg(long)]
    prefix: Option<String>,
    /// Flag the state stale in status after this long without one, ms.
    #[arg(long, default_value_t = 100)]
    stale_ms: u64,
    /// Publish diagnostics every N successful control steps (0: never).
    #[arg(long, default_value_t = 10)]
    diagnostics_every: u64,
    /// Configuration requests accepted per second (sustained).
    #[arg(long, default_value_t = 1000.0)]
    max_config_rate: f64,
    /// Configuration requests accepted in a burst.
    #[arg(long, default_value_t = 200.0)]
    config_burst: f64,
    /// The real-time flags, taken from the start for as long as the service serves (it
    /// cannot tell a real-time run from a lock-step one): `--priority` for the loop's
    /// threads (zenoh's, which step the controller), the CPUs kept awake, zenoh's
    /// low-latency transport.
    #[command(flatten)]
    realtime: RealTimeCli,
    /// How to reach the network (default: listen on tcp/127.0.0.1:7447).
    #[command(flatten)]
    zenoh: ZenohCli,
}

/// The default stack ([`node::default_stack`]: both feet supporting under a COM and a posture
/// task) on the soles found in `robot`'s URDF (`pfc_dynamics::feet`: `l_sole` and `r_sole`
/// on coman23), checked by a standing pose on them; or a refusal saying what to pass.
fn default_stack_for(model: &pfc_dynamics::Model, robot: &str) -> anyhow::Result<StackConfig> {
    use pfc_dynamics::{collision, feet, stand};
    let refuse = |why: String| {
        anyhow::anyhow!(
            "robot '{}' without --stack: {why}; pass --stack FILE, a stack whose contacts name \
             this robot's sole frames (docs/protocol.md)",
            model.name
        )
    };
    let shapes = collision::load_collisions(robot, model).map_err(|e| refuse(e.to_string()))?;
    let found = feet::find_feet(model, &shapes, &Default::default())
        .map_err(|e| refuse(format!("no default stack: {e}")))?;
    stand::stand(model, &found, &Default::default()).map_err(|e| {
        refuse(format!(
            "the soles found ('{}', '{}') give no standing pose: {e}",
            found.left.frame_name, found.right.frame_name
        ))
    })?;
    let mut stack = node::default_stack();
    for (contact, sole) in stack.contacts.iter_mut().zip(found.both()) {
        contact.frame = pfc_service::sole_frame(sole);
        eprintln!(
            "pfc-service: no --stack: contact '{}' on the {} sole {} (pfc stand --robot \
             shows how it was found)",
            contact.name,
            sole.side.name(),
            serde_json::to_string(&contact.frame)?
        );
    }
    // The frames are the model's own (found in it): the node builds the controller once.
    Ok(stack)
}

fn config(args: Args) -> anyhow::Result<NodeConfig> {
    let model = pfc_dynamics::models::load(&args.robot)
        .with_context(|| format!("loading robot '{}'", args.robot))?;
    for w in &model.warnings {
        eprintln!("pfc-service: warning: {w}");
    }
    let stack = match &args.stack {
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .with_context(|| format!("reading {}", path.display()))?;
            serde_json::from_str::<StackConfig>(&text)
                .with_context(|| format!("parsing the stack {}", path.display()))?
        }
        None => default_stack_for(&model, &args.robot)?,
    };
    let keys = match &args.prefix {
        Some(p) => Keys::new(p)?,
        None => Keys::for_robot(&model.name).with_context(|| {
            format!(
                "the robot's name '{}' makes no valid prefix: give --prefix",
                model.name
            )
        })?,
    };
    anyhow::ensure!(
        args.max_config_rate > 0.0 && args.config_burst >= 1.0,
        "--max-config-rate must be positive and --config-burst at least 1"
    );
    anyhow::ensure!(args.stale_ms > 0, "--stale-ms must be positive");
    Ok(NodeConfig {
        robot: model.name.clone(),
        model,
        stack,
        keys,
        zenoh: ZenohArgs {
            low_latency: args.realtime.low_latency(),
            ..args.zenoh.layers(DefaultEndpoint::Listen(DEFAULT_ENDPOINT))
        },
        settings: CoreSettings {
            stale_after: Duration::from_millis(args.stale_ms),
            diagnostics_every: args.diagnostics_every,
            config_rate: args.max_config_rate,
            config_burst: args.config_burst,
        },
    })
}

fn main() -> ExitCode {
    let args = Args::parse();
    // Before any runtime thread exists, so that they all inherit it.
    args.realtime.raise_priority("pfc-service");
    let _awake = args.realtime.start_keep_awake("pfc-service");
    let result = config(args).and_then(|config| {
        // Two workers: the control loop itself runs in zenoh's receive threads.
        let rt = tokio::runtime::Builder::new_multi_thread()
            .worker_threads(2)
            .enable_all()
            .build()
            .context("starting the tokio runtime")?;
        rt.block_on(node::run(config)).map_err(anyhow::Error::from)
    });
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("pfc-service: error: {e:#}");
            ExitCode::from(2)
        }
    }
}
