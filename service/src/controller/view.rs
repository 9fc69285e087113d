//! The controller's configuration as status reports it: contacts with their phase and row
//! modes, tasks with their gains and targets, the settings.

use pfc_proto::messages::{ConfigView, ContactView, PhaseView, RowModeView, RowView, TaskView};

use super::Controller;
use crate::contact::{Phase, RowMode};
use crate::task::TaskSpec;

impl Controller {
    /// The configuration at time `t`, as status reports it.
    pub fn config_view(&self, t: f64) -> ConfigView {
        let c = self;
        let model = c.model();
        let contacts = c
            .contacts()
            .iter()
            .map(|k| ContactView {
                name: k.name.clone(),
                frame: model.frames[k.point.frame].name.clone(),
                kind: k.kind,
                phase: match k.phase {
                    Phase::Active => PhaseView::Active,
                    Phase::Breaking { .. } => PhaseView::Breaking,
                    Phase::Making { .. } => PhaseView::Making,
                },
                rows: k.rows[..k.nrows()]
                    .iter()
                    .enumerate()
                    .map(|(row, m)| match m {
                        RowMode::Supporting => RowView {
                            row,
                            mode: RowModeView::Supporting,
                            target: None,
                            goal: None,
                        },
                        RowMode::Force(r) => RowView {
                            row,
                            mode: RowModeView::Force,
                            target: Some(r.sample(t).x),
                            goal: Some(r.to),
                        },
                        RowMode::Handover { force, .. } => RowView {
                            row,
                            mode: RowModeView::Handover,
                            target: Some(*force),
                            goal: None,
                        },
                    })
                    .collect(),
            })
            .collect();
        let tasks = c
            .tasks()
            .iter()
            .map(|k| {
                let (kind, target) = match &k.spec {
                    TaskSpec::Com { reference, .. } => ("com", Some(reference.target())),
                    TaskSpec::Frame { position, .. } => ("frame", Some(position.target())),
                    TaskSpec::Posture { .. } => ("posture", None),
                };
                TaskView {
                    name: k.name.clone(),
                    kind: kind.into(),
                    kp: k.kp.sample(t).x,
                    kd: k.kd.sample(t).x,
                    target,
                }
            })
            .collect();
        ConfigView {
            contacts,
            pending_contacts: c.pending_contacts().map(String::from).collect(),
            tasks,
            settings: c.settings().clone(),
        }
    }
}
