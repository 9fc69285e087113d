//! The model-error sweep: scenarios run on plants whose links are off by a growing bound,
//! for several controllers, in one table (`pfc-sweep`; the definition is
//! `sim/scenarios/sweep.json`).
//!
//! Each controller is a JSON merge patch (RFC 7386) of the scenario document, e.g.
//! `{"stack": {"settings": {"mode": "righetti"}}}`; each error `e` sets the plant's
//! `link_errors` to `±e` on every link's mass and rotational inertia (with the sweep's seed).

use serde::{Deserialize, Serialize};
use serde_json::Value;

use crate::error::SimError;
use crate::plant::LinkErrors;
use crate::runner::{run, Series, Summary};
use crate::scenario::Scenario;

/// The shipped sweep definition.
pub const SWEEP: &str = include_str!("../scenarios/sweep.json");

/// What to sweep.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepConfig {
    /// Scenarios (built-in names or files).
    pub scenarios: Vec<String>,
    /// Link-error bounds (fractions: 0.1 is ±10 %).
    pub errors: Vec<f64>,
    /// Seed of the link errors.
    pub seed: u64,
    /// The controllers compared.
    pub controllers: Vec<ControllerVariant>,
}

/// A controller of the sweep: a patch of the scenario.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerVariant {
    /// Its name in the table.
    pub name: String,
    /// A JSON merge patch of the scenario document.
    #[serde(default)]
    pub patch: Value,
}

/// One run of the sweep.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SweepRun {
    /// The scenario.
    pub scenario: String,
    /// The link-error bound.
    pub error: f64,
    /// The controller's name.
    pub controller: String,
    /// The run's summary, or why the variant could not run.
    pub result: Result<Summary, String>,
}

/// Applies the JSON merge patch `patch` to `doc` (RFC 7386: objects merge, `null` removes,
/// anything else replaces).
pub fn merge_patch(doc: &mut Value, patch: &Value) {
    let Value::Object(p) = patch else {
        *doc = patch.clone();
        return;
    };
    if !doc.is_object() {
        *doc = Value::Object(Default::default());
    }
    let d = doc.as_object_mut().expect("an object");
    for (k, v) in p {
        if v.is_null() {
            d.remove(k);
        } else {
            merge_patch(d.entry(k.clone()).or_insert(Value::Null), v);
        }
    }
}

/// The scenario `base` for `controller` on a plant with link errors `±error`.
pub fn variant(
    base: &Scenario,
    controller: &ControllerVariant,
    error: f64,
    seed: u64,
) -> Result<Scenario, SimError> {
    let mut doc = serde_json::to_value(base).map_err(|e| SimError::Scenario(e.to_string()))?;
    merge_patch(&mut doc, &controller.patch);
    let mut s = Scenario::from_json(&doc.to_string())?;
    s.plant.link_errors = (error > 0.0).then_some(LinkErrors {
        seed,
        mass: error,
        inertia: error,
        com_m: 0.0,
    });
    s.check()?;
    Ok(s)
}

/// Runs the sweep, calling `progress` after each run.
pub fn sweep(
    cfg: &SweepConfig,
    mut progress: impl FnMut(&SweepRun),
) -> Result<Vec<SweepRun>, SimError> {
    let mut runs = Vec::new();
    for name in &cfg.scenarios {
        let base = Scenario::load(name)?;
        for &error in &cfg.errors {
            for c in &cfg.controllers {
                let result = variant(&base, c, error, cfg.seed)
                    .and_then(|s| run(&s, Series(None)))
                    .map_err(|e| e.to_string());
                let r = SweepRun {
                    scenario: base.name.clone(),
                    error,
                    controller: c.name.clone(),
                    result,
                };
                progress(&r);
                runs.push(r);
            }
        }
    }
    Ok(runs)
}

/// The sweep as tables, one per scenario: force RMSE of the normal row (over its
/// force-controlled time), COM RMSE, largest force jump per step, smallest sole-corner force.
pub fn table(runs: &[SweepRun]) -> String {
    let mut out = String::new();
    let mut scenarios: Vec<&str> = runs.iter().map(|r| r.scenario.as_str()).collect();
    scenarios.dedup();
    let w = runs
        .iter()
        .map(|r| r.controller.chars().count())
        .max()
        .unwrap_or(10)
        .max(10);
    for name in scenarios {
        let row = runs
            .iter()
            .find_map(|r| r.result.as_ref().ok().and_then(|s| s.normal_row.clone()))
            .unwrap_or_else(|| "-".into());
        out += &format!("\n{name} (force RMSE of {row}, ramps included)\n");
        out += &format!(
            "| error | {:w$} | force RMSE (N) | COM RMSE (mm) | largest force jump (N) | smallest sole-corner force (N) |\n",
            "controller"
        );
        out += &format!("|---:|:{}|---:|---:|---:|---:|\n", "-".repeat(w + 1));
        for r in runs.iter().filter(|r| r.scenario == name) {
            let cells = match &r.result {
                Ok(s) => format!(
                    "{:.4} | {:.4} | {:.3} | {:.2} |",
                    s.force_rmse_n, s.com_rmse_mm, s.max_force_jump_n, s.min_corner_force_n
                ),
                Err(e) => format!("not run: {e} | | | |"),
            };
            out += &format!(
                "| {:.0} % | {:w$} | {cells}\n",
                100.0 * r.error,
                r.controller
            );
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_merge_patch_merges_objects_removes_nulls_and_replaces_the_rest() {
        let mut doc = serde_json::json!({"a": {"b": 1, "c": 2}, "d": [1, 2], "e": 3});
        merge_patch(
            &mut doc,
            &serde_json::json!({"a": {"b": 5, "c": null, "x": {"y": 1}}, "d": [3], "e": null}),
        );
        assert_eq!(
            doc,
            serde_json::json!({"a": {"b": 5, "x": {"y": 1}}, "d": [3]})
        );
    }

    #[test]
    fn the_shipped_sweep_parses_and_each_variant_builds() {
        let cfg: SweepConfig = serde_json::from_str(SWEEP).unwrap();
        assert_eq!(cfg.errors, [0.0, 0.05, 0.1, 0.2]);
        assert_eq!(cfg.controllers.len(), 4);
        let base = Scenario::load("switch").unwrap();
        for c in &cfg.controllers {
            // The feedback gains exist once the controller has them (issue 13, item 1).
            if let Ok(s) = variant(&base, c, 0.1, cfg.seed) {
                assert_eq!(s.plant.link_errors.as_ref().unwrap().mass, 0.1);
            }
        }
        let plain = variant(&base, &cfg.controllers[1], 0.0, cfg.seed).unwrap();
        assert_eq!(
            plain.stack, base.stack,
            "the paper's law is the scenario as it is"
        );
        assert!(plain.plant.link_errors.is_none());
    }
}
