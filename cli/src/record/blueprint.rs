//! The layout the viewer opens on: the robot in 3D (with the event log under it) beside the
//! contact-force and COM plots; torques, timing and task errors in tabs below them.

use rerun::blueprint::components::PlayState;
use rerun::blueprint::{
    Blueprint, Horizontal, Spatial3DView, Tabs, TextLogView, TimePanel, TimeSeriesView, Vertical,
};

use super::paths;

/// The blueprint of a pfc recording (the sim-time timeline selected, following the latest
/// data).
pub fn blueprint() -> Blueprint {
    let left = Vertical::new([
        Spatial3DView::new("Robot").with_origin(paths::WORLD).into(),
        TextLogView::new("Events").with_origin(paths::EVENTS).into(),
    ])
    .with_row_shares([3.0, 1.0]);
    let right = Vertical::new([
        TimeSeriesView::new("Contact forces (N): target and measured")
            .with_origin(paths::FORCE)
            .into(),
        TimeSeriesView::new("COM (m) and its target")
            .with_origin(paths::COM)
            .into(),
        Tabs::new([
            TimeSeriesView::new("Torques (N·m)")
                .with_origin(paths::TORQUE)
                .into(),
            TimeSeriesView::new("Task errors")
                .with_origin(paths::TASK_ERROR)
                .into(),
            TimeSeriesView::new("Timing (µs)")
                .with_origin(paths::TIMING)
                .into(),
        ])
        .into(),
    ])
    .with_row_shares([1.0, 1.0, 1.0]);
    Blueprint::new(Horizontal::new([left.into(), right.into()]).with_column_shares([1.2, 1.0]))
        // Following: a live recording shows the latest data; a saved one opens on its end.
        .with_time_panel(
            TimePanel::new()
                .with_timeline(paths::SIM_TIME)
                .with_play_state(PlayState::Following),
        )
}
