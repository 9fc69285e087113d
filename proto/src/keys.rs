//! The key-expression layout of one robot's controller on Zenoh.
//!
//! Every key lives under a prefix, by default `pfc/<robot>` (e.g. `pfc/coman23`):
//!
//! | key | kind | from → to | payload |
//! |---|---|---|---|
//! | `<prefix>/state` | put | sim → service | [`State`](crate::messages::State) |
//! | `<prefix>/torque` | put | service → sim | [`Torque`](crate::messages::Torque) |
//! | `<prefix>/config` | queryable | client → service | [`ConfigRequest`](crate::messages::ConfigRequest) → [`ConfigReply`](crate::messages::ConfigReply) |
//! | `<prefix>/status` | queryable | client → service | (no payload) → [`StatusReply`](crate::messages::StatusReply) |
//! | `<prefix>/diagnostics` | put | service → clients | [`Diagnostics`](crate::messages::Diagnostics) |
//! | `<prefix>/run` | queryable | sim → service | [`RunRequest`](crate::messages::RunRequest) → [`RunReply`](crate::messages::RunReply) |
//! | `<prefix>/trace` | put | sim → clients | [`Trace`](crate::messages::Trace) |
//! | `<prefix>/scene` | put and queryable | sim → clients | [`Scene`](crate::messages::Scene) |
//! | `<prefix>/events` | put | sim → clients | [`Event`](crate::messages::Event) |
//! | `<prefix>/alive/service` | liveliness token | service | — |
//! | `<prefix>/alive/sim` | liveliness token | sim | — |
//!
//! ```
//! use pfc_proto::keys::Keys;
//! let keys = Keys::for_robot("coman23").unwrap();
//! assert_eq!(keys.state(), "pfc/coman23/state");
//! assert_eq!(keys.alive_service(), "pfc/coman23/alive/service");
//! ```

/// The first chunk of the default prefix.
pub const DEFAULT_ROOT: &str = "pfc";
/// Suffix of the state key (sim → service).
pub const STATE: &str = "state";
/// Suffix of the torque key (service → sim).
pub const TORQUE: &str = "torque";
/// Suffix of the configuration queryable.
pub const CONFIG: &str = "config";
/// Suffix of the status queryable.
pub const STATUS: &str = "status";
/// Suffix of the diagnostics key (service → clients).
pub const DIAGNOSTICS: &str = "diagnostics";
/// Suffix of the run queryable (sim → service).
pub const RUN: &str = "run";
/// Suffix of the trace key (sim → clients).
pub const TRACE: &str = "trace";
/// Suffix of the scene key and queryable (sim → clients).
pub const SCENE: &str = "scene";
/// Suffix of the events key (sim → clients).
pub const EVENTS: &str = "events";
/// Suffix of the service's liveliness token.
pub const ALIVE_SERVICE: &str = "alive/service";
/// Suffix of the sim's liveliness token.
pub const ALIVE_SIM: &str = "alive/sim";

/// A prefix that is not a valid, wildcard-free key expression.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("invalid key prefix '{prefix}': {why}")]
pub struct KeyError {
    /// The prefix given.
    pub prefix: String,
    /// What is wrong with it.
    pub why: String,
}

/// The keys of one controller, under a prefix.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Keys {
    prefix: String,
}

impl Keys {
    /// The keys under `prefix`: one or more `/`-separated chunks, none empty, without the
    /// wildcard and reserved characters `* $ ? #` (so a prefix is a plain key, not a pattern).
    pub fn new(prefix: &str) -> Result<Self, KeyError> {
        let err = |why: &str| KeyError {
            prefix: prefix.to_string(),
            why: why.to_string(),
        };
        if prefix.is_empty() {
            return Err(err("it is empty"));
        }
        if prefix.split('/').any(str::is_empty) {
            return Err(err(
                "it has an empty chunk (a leading, trailing or double '/')",
            ));
        }
        if let Some(c) = prefix
            .chars()
            .find(|c| matches!(c, '*' | '$' | '?' | '#') || c.is_whitespace() || c.is_control())
        {
            return Err(err(&format!(
                "it contains '{}' (wildcards, '$', '?', '#' and spaces are not allowed)",
                c.escape_default()
            )));
        }
        Ok(Self {
            prefix: prefix.to_string(),
        })
    }

    /// The default keys of a robot: prefix `pfc/<robot>`, the name made one key chunk by
    /// [`robot_chunk`].
    pub fn for_robot(robot: &str) -> Result<Self, KeyError> {
        Self::new(&default_prefix(&robot_chunk(robot)))
    }

    /// The prefix.
    pub fn prefix(&self) -> &str {
        &self.prefix
    }

    fn key(&self, suffix: &str) -> String {
        format!("{}/{suffix}", self.prefix)
    }

    /// `<prefix>/state`: [`State`](crate::messages::State) from the sim.
    pub fn state(&self) -> String {
        self.key(STATE)
    }

    /// `<prefix>/torque`: [`Torque`](crate::messages::Torque) from the service.
    pub fn torque(&self) -> String {
        self.key(TORQUE)
    }

    /// `<prefix>/config`: the configuration queryable.
    pub fn config(&self) -> String {
        self.key(CONFIG)
    }

    /// `<prefix>/status`: the status queryable.
    pub fn status(&self) -> String {
        self.key(STATUS)
    }

    /// `<prefix>/diagnostics`: [`Diagnostics`](crate::messages::Diagnostics) from the service.
    pub fn diagnostics(&self) -> String {
        self.key(DIAGNOSTICS)
    }

    /// `<prefix>/run`: the queryable where a sim starts a run.
    pub fn run(&self) -> String {
        self.key(RUN)
    }

    /// `<prefix>/trace`: [`Trace`](crate::messages::Trace) from the sim.
    pub fn trace(&self) -> String {
        self.key(TRACE)
    }

    /// `<prefix>/scene`: [`Scene`](crate::messages::Scene) from the sim.
    pub fn scene(&self) -> String {
        self.key(SCENE)
    }

    /// `<prefix>/events`: [`Event`](crate::messages::Event) from the sim.
    pub fn events(&self) -> String {
        self.key(EVENTS)
    }

    /// `<prefix>/alive/service`: the service's liveliness token.
    pub fn alive_service(&self) -> String {
        self.key(ALIVE_SERVICE)
    }

    /// `<prefix>/alive/sim`: the sim's liveliness token.
    pub fn alive_sim(&self) -> String {
        self.key(ALIVE_SIM)
    }

    /// `<prefix>/alive/*`: every liveliness token of this controller.
    pub fn alive_any(&self) -> String {
        self.key("alive/*")
    }
}

/// `pfc/<robot>`.
pub fn default_prefix(robot: &str) -> String {
    format!("{DEFAULT_ROOT}/{robot}")
}

/// A robot's name as one key chunk: ASCII letters, digits, `_`, `-` and `.` are kept, any
/// other character (a `/` of a path, a wildcard, a space) becomes `_`; an empty name is
/// `robot`. Every program makes a robot's default prefix with it, so that `pfc-service
/// --robot talos.urdf` and `pfc status --robot talos.urdf` meet under the URDF's name.
pub fn robot_chunk(name: &str) -> String {
    if name.is_empty() {
        return "robot".into();
    }
    name.chars()
        .map(|c| match c {
            'a'..='z' | 'A'..='Z' | '0'..='9' | '_' | '-' | '.' => c,
            _ => '_',
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_robot_name_is_one_clean_chunk() {
        assert_eq!(robot_chunk("coman23"), "coman23");
        assert_eq!(robot_chunk("g1_29dof_rev_1_0"), "g1_29dof_rev_1_0");
        assert_eq!(robot_chunk("my robot/v2*"), "my_robot_v2_");
        assert_eq!(robot_chunk(""), "robot");
        let k = Keys::for_robot("iCub 2.5").unwrap();
        assert_eq!(k.prefix(), "pfc/iCub_2.5");
    }

    #[test]
    fn layout() {
        let k = Keys::for_robot("coman23").unwrap();
        assert_eq!(k.prefix(), "pfc/coman23");
        assert_eq!(k.torque(), "pfc/coman23/torque");
        assert_eq!(k.config(), "pfc/coman23/config");
        assert_eq!(k.status(), "pfc/coman23/status");
        assert_eq!(k.diagnostics(), "pfc/coman23/diagnostics");
        assert_eq!(k.alive_sim(), "pfc/coman23/alive/sim");
        assert_eq!(k.run(), "pfc/coman23/run");
        assert_eq!(k.trace(), "pfc/coman23/trace");
        assert_eq!(k.scene(), "pfc/coman23/scene");
        assert_eq!(k.events(), "pfc/coman23/events");
        assert_eq!(k.alive_any(), "pfc/coman23/alive/*");
    }

    #[test]
    fn bad_prefixes() {
        for p in [
            "", "/pfc", "pfc/", "pfc//x", "pfc/*", "pfc/**", "a b", "pfc/$x", "a?b",
        ] {
            let e = Keys::new(p).unwrap_err();
            assert!(e.to_string().starts_with("invalid key prefix"), "{e}");
        }
        assert!(Keys::new("lab/robot-1/pfc").is_ok());
    }
}
