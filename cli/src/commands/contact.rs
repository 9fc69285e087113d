//! `pfc contact add|remove`: make or break a contact with a smooth transition.

use pfc_proto::config::{ContactConfig, ContactKind, ForceRow, FrameRef};

use crate::args::{block_on, NetArgs};
use pfc_client::PfcClient;

/// Arguments of `pfc contact`.
#[derive(clap::Args, Debug)]
pub struct ContactArgs {
    /// Add or remove.
    #[command(subcommand)]
    pub action: ContactAction,
}

/// `add` or `remove`.
#[derive(clap::Subcommand, Debug)]
pub enum ContactAction {
    /// Make a contact: added when its measured normal force passes the threshold (or at once
    /// with --immediate), its rows ramped from the measured force to their targets.
    Add(AddArgs),
    /// Break a contact: its force ramps to zero, then it is removed and its pose held.
    Remove(RemoveArgs),
}

/// Arguments of `pfc contact add`.
#[derive(clap::Args, Debug)]
pub struct AddArgs {
    /// The contact's name.
    #[arg(long)]
    pub name: String,
    /// The contact frame (a URDF link or joint name).
    #[arg(long)]
    pub frame: String,
    /// A point offset `x,y,z` in that frame, m.
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    pub offset: Vec<f64>,
    /// point (3 rows) or surface (6 rows).
    #[arg(long, default_value = "point")]
    pub kind: String,
    /// The first row's direction `x,y,z` (the normal, towards the robot), world axes.
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    pub normal: Vec<f64>,
    /// A force-controlled row and its target, `ROW=TARGET` (repeatable); the other rows
    /// support once the ramp ends.
    #[arg(long = "force", value_parser = parse_force_row, allow_hyphen_values = true)]
    pub force: Vec<ForceRow>,
    /// Ramp time after touching, s.
    #[arg(long, default_value_t = 1.0)]
    pub duration: f64,
    /// A task to remove once touching (the approach).
    #[arg(long)]
    pub release_task: Option<String>,
    /// Add it at once, without waiting for a measured force.
    #[arg(long)]
    pub immediate: bool,
    /// Print the service's reply as JSON.
    #[arg(long)]
    pub json: bool,
    /// How to reach the service.
    #[command(flatten)]
    pub net: NetArgs,
}

/// Arguments of `pfc contact remove`.
#[derive(clap::Args, Debug)]
pub struct RemoveArgs {
    /// The contact's name.
    #[arg(long)]
    pub name: String,
    /// Ramp time of its force to zero, s.
    #[arg(long, default_value_t = 1.0)]
    pub duration: f64,
    /// Print the service's reply as JSON.
    #[arg(long)]
    pub json: bool,
    /// How to reach the service.
    #[command(flatten)]
    pub net: NetArgs,
}

fn parse_force_row(s: &str) -> Result<ForceRow, String> {
    let (row, target) = s
        .split_once('=')
        .ok_or_else(|| format!("'{s}': expected ROW=TARGET, e.g. 0=20"))?;
    Ok(ForceRow {
        row: row
            .trim()
            .parse()
            .map_err(|e| format!("row '{row}': {e}"))?,
        target: target
            .trim()
            .parse()
            .map_err(|e| format!("target '{target}': {e}"))?,
    })
}

impl AddArgs {
    /// The contact these arguments describe.
    pub fn contact(&self) -> anyhow::Result<ContactConfig> {
        let kind = match self.kind.as_str() {
            "point" => ContactKind::Point,
            "surface" => ContactKind::Surface,
            other => anyhow::bail!("--kind '{other}': expected point or surface"),
        };
        let frame = if self.offset.is_empty() {
            FrameRef::Named(self.frame.clone())
        } else {
            FrameRef::Offset {
                link: self.frame.clone(),
                offset: super::com::vec3(&self.offset, "--offset")?,
            }
        };
        let normal = if self.normal.is_empty() {
            None
        } else {
            Some(super::com::vec3(&self.normal, "--normal")?)
        };
        Ok(ContactConfig {
            name: self.name.clone(),
            frame,
            kind,
            directions: None,
            normal,
            force_control: self.force.clone(),
            force_gains: None,
            limits: Default::default(),
        })
    }
}

/// Runs `pfc contact`.
pub fn run(args: ContactArgs) -> anyhow::Result<()> {
    match args.action {
        ContactAction::Add(a) => {
            let contact = a.contact()?;
            let config = a.net.client_config()?;
            block_on(async move {
                let client = PfcClient::connect(config).await?;
                let reply = client
                    .add_contact(contact, a.duration, a.release_task.as_deref(), a.immediate)
                    .await;
                let _ = client.close().await;
                let reply = reply?;
                let when = if a.immediate { "now" } else { "once touching" };
                let what = format!(
                    "contact '{}' on '{}' added {when}, ramp {} s",
                    a.name, a.frame, a.duration
                );
                super::status::print_accepted(&reply, &what, a.json);
                Ok(())
            })?
        }
        ContactAction::Remove(r) => {
            let config = r.net.client_config()?;
            block_on(async move {
                let client = PfcClient::connect(config).await?;
                let reply = client.remove_contact(&r.name, r.duration).await;
                let _ = client.close().await;
                let reply = reply?;
                let what = format!(
                    "contact '{}' breaking: force to zero over {} s",
                    r.name, r.duration
                );
                super::status::print_accepted(&reply, &what, r.json);
                Ok(())
            })?
        }
    }
}
