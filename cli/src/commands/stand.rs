//! `pfc stand`: a standing configuration for a biped from its URDF, as a scenario's
//! `initial` block (JSON): soles flat on the ground, the COM over their middle, knees bent
//! (or an SRDF's pose).
//!
//! ```text
//! pfc stand --robot talos_reduced.urdf
//! pfc stand --robot talos_reduced.urdf --srdf talos.srdf            # its half_sitting
//! pfc stand --robot g1.urdf --left-sole left_ankle_roll_link --sole-size 0.17,0.06
//! ```

use std::path::PathBuf;

use anyhow::Context;
use pfc_dynamics::feet::{FeetOptions, Sole, SoleSource};
use pfc_dynamics::stand::StandOptions;
use pfc_sim::template::{initial_block, RobotOptions, RobotSetup};

/// How to find a robot's feet, hand and standing pose (shared by `pfc stand` and
/// `pfc scenario new`).
#[derive(clap::Args, Debug, Clone)]
pub struct RobotArgs {
    /// `coman23` (built in) or a URDF file.
    #[arg(long, default_value = "coman23")]
    pub robot: String,
    /// The left sole's frame (default: found, see docs/your_robot.md).
    #[arg(long)]
    pub left_sole: Option<String>,
    /// The right sole's frame.
    #[arg(long)]
    pub right_sole: Option<String>,
    /// Both soles' rectangle, LENGTH,WIDTH in m, centred on the sole frames (default: from
    /// the corner frames or the collision geometry).
    #[arg(long, value_delimiter = ',', value_name = "LENGTH,WIDTH")]
    pub sole_size: Option<Vec<f64>>,
    /// How far the base is lowered from straight legs, as a fraction of the leg's length.
    #[arg(long, default_value_t = 0.05)]
    pub crouch: f64,
    /// An SRDF file whose pose (`--pose`) the standing pose is taken closest to, instead of
    /// bent knees.
    #[arg(long)]
    pub srdf: Option<PathBuf>,
    /// The SRDF's group_state.
    #[arg(long, default_value = "half_sitting")]
    pub pose: String,
    /// The right hand's frame, for the wall (default: found).
    #[arg(long)]
    pub hand: Option<String>,
}

impl RobotArgs {
    /// The options these arguments give.
    pub fn options(&self) -> anyhow::Result<RobotOptions> {
        let reference = match &self.srdf {
            None => None,
            Some(path) => {
                let text = std::fs::read_to_string(path)
                    .with_context(|| format!("reading {}", path.display()))?;
                Some(
                    pfc_dynamics::srdf::group_state(&text, &self.pose)
                        .with_context(|| format!("{}", path.display()))?,
                )
            }
        };
        let sole_size = match self.sole_size.as_deref() {
            None => None,
            Some([l, w]) => Some([*l, *w]),
            Some(other) => anyhow::bail!(
                "--sole-size takes LENGTH,WIDTH (two numbers, m), not {} of them",
                other.len()
            ),
        };
        Ok(RobotOptions {
            feet: FeetOptions {
                left: self.left_sole.clone(),
                right: self.right_sole.clone(),
                sole_size,
            },
            stand: StandOptions {
                crouch: self.crouch,
                reference,
            },
            hand: self.hand.clone(),
        })
    }

    /// The robot, measured; a URDF by its absolute path (a scenario written anywhere finds
    /// it).
    pub fn measure(&self) -> anyhow::Result<RobotSetup> {
        let robot = if self.robot == "coman23" {
            self.robot.clone()
        } else {
            std::fs::canonicalize(&self.robot)
                .with_context(|| format!("robot '{}'", self.robot))?
                .to_string_lossy()
                .into_owned()
        };
        RobotSetup::measure(&robot, &self.options()?)
            .with_context(|| format!("robot '{}'", self.robot))
    }
}

/// Arguments of `pfc stand`.
#[derive(clap::Args, Debug)]
pub struct StandArgs {
    /// The robot and how to find its feet.
    #[command(flatten)]
    pub robot: RobotArgs,
    /// Write the initial block to this file instead of standard output.
    #[arg(long, short)]
    pub output: Option<PathBuf>,
}

/// Runs `pfc stand`: the initial block on standard output (or `--output`), what was found
/// on standard error.
pub fn run(args: StandArgs) -> anyhow::Result<()> {
    let setup = args.robot.measure()?;
    for sole in setup.feet.both() {
        eprintln!("pfc stand: {}", describe(sole));
    }
    let s = &setup.standing;
    let knees: Vec<String> = s
        .knees
        .iter()
        .map(|k| format!("{k} {:.3} rad", s.joints[k]))
        .collect();
    eprintln!(
        "pfc stand: {} ({:.2} kg): base at {:.4} m over the soles, COM at ({:.4}, {:.4}, \
         {:.4}) m over their middle, knees {}; flat to {:.1e}",
        setup.model.name,
        setup.mass,
        s.q[2],
        s.com.x,
        s.com.y,
        s.com.z,
        if knees.is_empty() {
            "as the SRDF's pose".to_string()
        } else {
            knees.join(", ")
        },
        s.residual
    );
    let text =
        serde_json::to_string_pretty(&serde_json::json!({"initial": initial_block(&setup)}))?;
    match &args.output {
        Some(p) => {
            std::fs::write(p, text + "\n").with_context(|| format!("writing {}", p.display()))?
        }
        None => println!("{text}"),
    }
    Ok(())
}

/// One line on a sole: its frame, rectangle and where it came from.
pub fn describe(sole: &Sole) -> String {
    let source = match &sole.source {
        SoleSource::Given => "given".to_string(),
        SoleSource::CornerFrames(names) => format!("corner frames {}", names.join(", ")),
        SoleSource::Collision => "collision geometry".to_string(),
    };
    let frame = if sole.offset == nalgebra::Vector3::zeros() {
        format!("'{}'", sole.frame_name)
    } else {
        format!(
            "'{}' + [{:.4}, {:.4}, {:.4}]",
            sole.frame_name, sole.offset.x, sole.offset.y, sole.offset.z
        )
    };
    format!(
        "{} sole {frame}: {:.3} × {:.3} m, x in [{:.4}, {:.4}], y in [{:.4}, {:.4}] ({source})",
        sole.side.name(),
        sole.length(),
        sole.width(),
        sole.x[0],
        sole.x[1],
        sole.y[0],
        sole.y[1],
    )
}
