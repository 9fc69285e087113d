//! `pfc scenario`: the paper's tests for your robot (`new`), and a scenario file checked
//! before it is run (`check`).
//!
//! ```text
//! pfc scenario new --robot talos_reduced.urdf --template switch -o talos_switch.json
//! pfc scenario check talos_switch.json
//! pfc demo talos_switch.json          # or pfc-scenario talos_switch.json, in one process
//! ```

use std::path::PathBuf;

use anyhow::Context;
use pfc_sim::scenario::Scenario;
use pfc_sim::template::{from_setup, Template};
use serde_json::Value;

use super::stand::{describe, RobotArgs};

/// Arguments of `pfc scenario`.
#[derive(clap::Args, Debug)]
pub struct ScenarioArgs {
    /// `new` or `check`.
    #[command(subcommand)]
    pub command: ScenarioCommand,
}

/// `pfc scenario`'s subcommands.
#[derive(clap::Subcommand, Debug)]
pub enum ScenarioCommand {
    /// Generate one of the paper's tests for a robot, scaled by its mass, legs, soles and
    /// arm (docs/your_robot.md).
    New {
        /// The robot and how to find its parts.
        #[command(flatten)]
        robot: RobotArgs,
        /// Which test.
        #[arg(long, value_enum)]
        template: Template,
        /// Write the scenario to this file (default: standard output).
        #[arg(long, short)]
        output: Option<PathBuf>,
    },
    /// Check a scenario file: its JSON against the format (docs/scenario-format.md), its
    /// frames, joints, contacts and tasks against the robot and the events; the first error is
    /// named by its JSON path.
    Check {
        /// The scenario file.
        file: PathBuf,
    },
}

/// Runs `pfc scenario`.
pub fn run(args: ScenarioArgs) -> anyhow::Result<()> {
    match args.command {
        ScenarioCommand::New {
            robot,
            template,
            output,
        } => {
            let setup = robot.measure()?;
            for sole in setup.feet.both() {
                eprintln!("pfc scenario: {}", describe(sole));
            }
            eprintln!(
                "pfc scenario: {} ({:.2} kg), hand '{}' (arm {:.3} m)",
                setup.model.name, setup.mass, setup.hand, setup.arm_length
            );
            let scenario = from_setup(&setup, template)?;
            let text = serde_json::to_string_pretty(&scenario)? + "\n";
            match &output {
                Some(p) => {
                    std::fs::write(p, text).with_context(|| format!("writing {}", p.display()))?
                }
                None => print!("{text}"),
            }
            Ok(())
        }
        ScenarioCommand::Check { file } => {
            let text = std::fs::read_to_string(&file)
                .with_context(|| format!("reading {}", file.display()))?;
            let scenario = check(&text, file.parent())
                .map_err(|e| anyhow::anyhow!("{}: {e}", file.display()))?;
            println!(
                "{}: scenario '{}' is valid ({} s, {} events, robot {})",
                file.display(),
                scenario.name,
                scenario.duration,
                scenario.events.len(),
                scenario.robot
            );
            Ok(())
        }
    }
}

/// Checks a scenario document, its robot paths taken from `dir`: the format, the checks of
/// [`Scenario::from_json`], then the robot and every frame and joint it names (by building
/// the simulator). The error starts with the JSON path of what is wrong.
pub fn check(text: &str, dir: Option<&std::path::Path>) -> Result<Scenario, String> {
    let doc: Value = serde_json::from_str(text).map_err(|e| format!("not JSON: {e}"))?;
    let mut de = serde_json::Deserializer::from_str(text);
    let parsed: Result<Scenario, _> = serde_path_to_error::deserialize(&mut de);
    let mut scenario = parsed.map_err(|e| {
        let path = e.path().to_string();
        let path = if path == "." {
            "(top level)".to_string()
        } else {
            path
        };
        format!("{path}: {}", e.into_inner())
    })?;
    scenario.check().map_err(reason)?;
    let join = |robot: &mut String| {
        if robot != "coman23" && std::path::Path::new(robot.as_str()).is_relative() {
            if let Some(dir) = dir {
                *robot = dir.join(robot.as_str()).to_string_lossy().into_owned();
            }
        }
    };
    join(&mut scenario.robot);
    if let Some(r) = &mut scenario.plant.robot {
        join(r);
    }
    scenario.build().map_err(|e| {
        let why = reason(e);
        match quoted(&why).and_then(|name| find_string(&doc, name, "")) {
            Some(path) => format!("{path}: {why}"),
            None => why,
        }
    })?;
    let model = scenario.controller_model().map_err(reason)?;
    check_stack_and_events(&model, &scenario, &doc)?;
    Ok(scenario)
}

/// The initial stack built on the robot, and every event's names: the contacts and tasks it
/// changes exist by then (in the stack, added by an earlier event, or `<contact>_hold` after
/// the contact's removal; a task released or a hold ended at a touch stays nameable, the touch
/// being later), the frames it adds are the robot's, a stack it sets builds.
fn check_stack_and_events(
    model: &pfc_dynamics::Model,
    scenario: &Scenario,
    doc: &Value,
) -> Result<(), String> {
    use pfc_proto::config::ConfigChange as C;
    let at = |path: &str, e: pfc_service::ControlError| {
        let why = e.to_string();
        let sub = path
            .split('.')
            .try_fold(doc, |v, key| match key.split_once('[') {
                Some((k, i)) => v
                    .get(k)?
                    .get(i.trim_end_matches(']').parse::<usize>().ok()?),
                None => v.get(key),
            });
        match quoted(&why)
            .zip(sub)
            .and_then(|(name, v)| find_string(v, name, ""))
        {
            Some(rest) if rest != "." => format!("{path}.{rest}: {why}"),
            _ => format!("{path}: {why}"),
        }
    };
    pfc_service::check_stack(model, &scenario.stack).map_err(|e| at("stack", e))?;
    let mut contacts: Vec<String> = scenario
        .stack
        .contacts
        .iter()
        .map(|c| c.name.clone())
        .collect();
    let mut tasks: Vec<String> = scenario
        .stack
        .tasks
        .iter()
        .map(|t| t.name.clone())
        .collect();
    let mut order: Vec<usize> = (0..scenario.events.len()).collect();
    order.sort_by(|&a, &b| scenario.events[a].t.total_cmp(&scenario.events[b].t));
    for i in order {
        let path = format!("events[{i}].change");
        let unknown = |what: &str, name: &str, known: &[String]| {
            format!(
                "{path}: {what} '{name}' does not exist at t = {} (then: {})",
                scenario.events[i].t,
                known.join(", ")
            )
        };
        match &scenario.events[i].change {
            C::SetForce { contact, .. }
            | C::SetForceGains { contact, .. }
            | C::SupportRow { contact, .. }
                if !contacts.contains(contact) =>
            {
                return Err(unknown("contact", contact, &contacts));
            }
            C::RemoveContact { contact, .. } => {
                if !contacts.contains(contact) {
                    return Err(unknown("contact", contact, &contacts));
                }
                contacts.retain(|c| c != contact);
                tasks.insert(0, format!("{contact}_hold"));
            }
            C::SetFrame { task, .. }
            | C::SetPosture { task, .. }
            | C::SetGains { task, .. }
            | C::RemoveTask { task } => {
                if !tasks.contains(task) {
                    return Err(unknown("task", task, &tasks));
                }
                if matches!(&scenario.events[i].change, C::RemoveTask { .. }) {
                    tasks.retain(|t| t != task);
                }
            }
            C::SetCom {
                task: Some(task), ..
            } if !tasks.contains(task) => {
                return Err(unknown("task", task, &tasks));
            }
            C::AddContact {
                contact,
                release_task,
                ..
            } => {
                let mut stack = scenario.stack.clone();
                stack.contacts = vec![contact.clone()];
                stack.tasks.clear();
                pfc_service::check_stack(model, &stack).map_err(|e| at(&path, e))?;
                // The released task and the contact's `_hold` go at the touch, some time
                // later: both stay nameable.
                if let Some(task) = release_task {
                    if !tasks.contains(task) {
                        return Err(unknown("task", task, &tasks));
                    }
                }
                contacts.push(contact.name.clone());
            }
            C::AddTask { task, .. } => {
                let mut stack = scenario.stack.clone();
                stack.tasks = vec![task.clone()];
                pfc_service::check_stack(model, &stack).map_err(|e| at(&path, e))?;
                tasks.push(task.name.clone());
            }
            C::SetStack { stack } => {
                pfc_service::check_stack(model, stack)
                    .map_err(|e| at(&format!("{path}.stack"), e))?;
                contacts = stack.contacts.iter().map(|c| c.name.clone()).collect();
                tasks = stack.tasks.iter().map(|t| t.name.clone()).collect();
            }
            _ => {}
        }
    }
    Ok(())
}

/// What is wrong, without the error kind's prefix for a scenario's own errors.
fn reason(e: pfc_sim::SimError) -> String {
    match e {
        pfc_sim::SimError::Scenario(why) => why,
        other => other.to_string(),
    }
}

/// The first name in single quotes in `text`.
fn quoted(text: &str) -> Option<&str> {
    let start = text.find('\'')? + 1;
    let len = text[start..].find('\'')?;
    Some(&text[start..start + len])
}

/// The JSON path of the first string `s` in `v` (depth first, in document order).
fn find_string(v: &Value, s: &str, at: &str) -> Option<String> {
    match v {
        Value::String(x) if x == s => Some(if at.is_empty() { ".".into() } else { at.into() }),
        Value::Array(items) => items
            .iter()
            .enumerate()
            .find_map(|(i, x)| find_string(x, s, &format!("{at}[{i}]"))),
        Value::Object(map) => map.iter().find_map(|(k, x)| {
            let at = if at.is_empty() {
                k.clone()
            } else {
                format!("{at}.{k}")
            };
            find_string(x, s, &at)
        }),
        _ => None,
    }
}
