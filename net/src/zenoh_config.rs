//! The Zenoh session configuration, layered as in zenoh's own examples.
//!
//! 1. The default: peer mode, multicast scouting **off** (endpoints are explicit, so a test or a
//!    demo never talks to a stranger on the LAN), zenoh's defaults for everything else.
//! 2. A JSON5 file (`--config`): every value it sets replaces the default; multicast scouting
//!    stays off unless the file sets `scouting/multicast/enabled` itself.
//! 3. `--mode`, `--connect` (replaces `connect/endpoints`), `--listen` (replaces
//!    `listen/endpoints`).
//! 4. `--cfg KEY:VALUE` overrides, in order: `KEY` a config path (`scouting/gossip/enabled`),
//!    `VALUE` JSON5 (`false`, `["tcp/127.0.0.1:7447"]`); split at the first `:`.
//!
//! [`ZenohArgs::low_latency`] (the service's and the sim's sessions, unless `--no-low-latency`)
//! asks for zenoh's low-latency transport between 3 and 4, where the file does not say
//! otherwise: see its doc.
//!
//! Where a program goes without any endpoint or file is its [`DefaultEndpoint`], usually
//! [`DEFAULT_ENDPOINT`](crate::DEFAULT_ENDPOINT).

use std::path::PathBuf;

/// A Zenoh session mode.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// Peer: connects to peers and routers, routes nothing for others.
    Peer,
    /// Client: connects to one router (or peer) and goes through it.
    Client,
    /// Router: routes for clients and peers (a router-mode session replaces `zenohd`).
    Router,
}

impl Mode {
    /// The name zenoh's configuration uses.
    pub fn as_str(self) -> &'static str {
        match self {
            Mode::Peer => "peer",
            Mode::Client => "client",
            Mode::Router => "router",
        }
    }
}

impl std::str::FromStr for Mode {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "peer" => Ok(Mode::Peer),
            "client" => Ok(Mode::Client),
            "router" => Ok(Mode::Router),
            other => Err(format!(
                "unknown zenoh mode '{other}' (expected peer, client or router)"
            )),
        }
    }
}

/// The layers of a Zenoh configuration, as given on a command line.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ZenohArgs {
    /// A JSON5 configuration file.
    pub config_file: Option<PathBuf>,
    /// The session mode (default: peer).
    pub mode: Option<Mode>,
    /// Endpoints to connect to, e.g. `tcp/127.0.0.1:7447`.
    pub connect: Vec<String>,
    /// Endpoints to listen on.
    pub listen: Vec<String>,
    /// `KEY:VALUE` overrides, applied last, in order.
    pub cfg: Vec<String>,
    /// Zenoh's low-latency unicast transport (`transport/unicast/lowlatency`), with QoS off
    /// as zenoh requires (`transport/unicast/qos/enabled`), unless the file sets either.
    ///
    /// Each put is written to the socket by the thread that puts it, rather than queued for
    /// zenoh's transmit thread, which at 1 kHz sleeps between messages and has to be woken:
    /// one thread wake fewer each way (docs/realtime.md). It applies to a
    /// link whose two ends both ask for it; with any other peer zenoh negotiates its
    /// ordinary transport, without QoS. Two limits: a message must fit in one batch
    /// (`transport/link/tx/batch_size`, 64 kB: the loop's messages are 0.3 to 3 kB), and
    /// there are no priorities.
    pub low_latency: bool,
}

/// The config paths of [`ZenohArgs::low_latency`].
const LOW_LATENCY: &str = "transport/unicast/lowlatency";
const QOS: &str = "transport/unicast/qos/enabled";

/// The Zenoh options of every pfc program's command line (`#[command(flatten)]` it).
#[derive(clap::Args, Clone, Debug, Default, PartialEq)]
pub struct ZenohCli {
    /// A Zenoh JSON5 configuration file (layered over the default: peer, no multicast
    /// scouting).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Zenoh mode: peer, client or router.
    #[arg(long)]
    pub mode: Option<Mode>,
    /// Endpoints to connect to, e.g. tcp/127.0.0.1:7447 (repeatable or comma-separated).
    #[arg(long, value_delimiter = ',')]
    pub connect: Vec<String>,
    /// Endpoints to listen on (repeatable or comma-separated).
    #[arg(long, value_delimiter = ',')]
    pub listen: Vec<String>,
    /// Zenoh configuration override KEY:VALUE (VALUE in JSON5), applied last (repeatable).
    #[arg(long)]
    pub cfg: Vec<String>,
}

/// Where a program goes when its command line names no endpoint and no file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DefaultEndpoint<'a> {
    /// Listen here (the service, a router).
    Listen(&'a str),
    /// Connect here (the sim, clients).
    Connect(&'a str),
}

impl ZenohCli {
    /// The configuration layers, with `default` added when neither `--connect`, `--listen`
    /// nor `--config` is given.
    pub fn layers(self, default: DefaultEndpoint<'_>) -> ZenohArgs {
        let unset = self.connect.is_empty() && self.listen.is_empty() && self.config.is_none();
        let mut args = ZenohArgs {
            config_file: self.config,
            mode: self.mode,
            connect: self.connect,
            listen: self.listen,
            cfg: self.cfg,
            low_latency: false,
        };
        if unset {
            match default {
                DefaultEndpoint::Listen(ep) => args.listen.push(ep.to_string()),
                DefaultEndpoint::Connect(ep) => args.connect.push(ep.to_string()),
            }
        }
        args
    }
}

/// A configuration layer that zenoh refused.
#[derive(Debug, thiserror::Error)]
#[error("zenoh configuration: {0}")]
pub struct ZenohConfigError(pub String);

impl ZenohArgs {
    /// Explicit tcp endpoints: listen on `listen`, connect to `connect` (`host:port` each).
    pub fn tcp(listen: &[&str], connect: &[&str]) -> Self {
        Self {
            listen: listen.iter().map(|a| format!("tcp/{a}")).collect(),
            connect: connect.iter().map(|a| format!("tcp/{a}")).collect(),
            ..Self::default()
        }
    }

    /// Builds the layered configuration.
    pub fn build(&self) -> Result<zenoh::Config, ZenohConfigError> {
        let err = |what: String| move |e: zenoh::Error| ZenohConfigError(format!("{what}: {e}"));
        let mut config = zenoh::Config::default();
        let mut file_sets_transport = false;
        config
            .insert_json5("mode", "\"peer\"")
            .map_err(err("mode".into()))?;
        config
            .insert_json5("scouting/multicast/enabled", "false")
            .map_err(err("scouting/multicast/enabled".into()))?;
        if let Some(path) = &self.config_file {
            let text = std::fs::read_to_string(path)
                .map_err(|e| ZenohConfigError(format!("reading {}: {e}", path.display())))?;
            let file: serde_json::Value = json5::from_str(&text)
                .map_err(|e| ZenohConfigError(format!("parsing {}: {e}", path.display())))?;
            let mut from_file = zenoh::Config::from_json5(&text)
                .map_err(err(format!("loading {}", path.display())))?;
            let sets_multicast = file
                .pointer("/scouting/multicast/enabled")
                .is_some_and(|v| !v.is_null());
            if !sets_multicast {
                from_file
                    .insert_json5("scouting/multicast/enabled", "false")
                    .map_err(err("scouting/multicast/enabled".into()))?;
            }
            file_sets_transport = [LOW_LATENCY, QOS]
                .iter()
                .any(|k| file.pointer(&format!("/{k}")).is_some_and(|v| !v.is_null()));
            if file.get("mode").is_none() {
                from_file
                    .insert_json5("mode", "\"peer\"")
                    .map_err(err("mode".into()))?;
            }
            config = from_file;
        }
        if let Some(mode) = self.mode {
            config
                .insert_json5("mode", &format!("\"{}\"", mode.as_str()))
                .map_err(err("--mode".into()))?;
        }
        if !self.connect.is_empty() {
            config
                .insert_json5("connect/endpoints", &json_list(&self.connect))
                .map_err(err(format!("--connect {}", self.connect.join(","))))?;
        }
        if !self.listen.is_empty() {
            config
                .insert_json5("listen/endpoints", &json_list(&self.listen))
                .map_err(err(format!("--listen {}", self.listen.join(","))))?;
        }
        if self.low_latency && !file_sets_transport {
            config.insert_json5(QOS, "false").map_err(err(QOS.into()))?;
            config
                .insert_json5(LOW_LATENCY, "true")
                .map_err(err(LOW_LATENCY.into()))?;
        }
        for kv in &self.cfg {
            let (key, value) = kv.split_once(':').ok_or_else(|| {
                ZenohConfigError(format!(
                    "--cfg '{kv}': expected KEY:VALUE, e.g. scouting/gossip/enabled:false"
                ))
            })?;
            config
                .insert_json5(key, value)
                .map_err(err(format!("--cfg '{kv}'")))?;
        }
        let on = |key: &str| config.get_json(key).is_ok_and(|v| v == "true");
        if on(LOW_LATENCY) && on(QOS) {
            return Err(ZenohConfigError(format!(
                "{LOW_LATENCY} needs {QOS} false (zenoh's low-latency transport has no QoS): \
                 turn one of them off (--no-low-latency keeps zenoh's ordinary transport)"
            )));
        }
        Ok(config)
    }
}

fn json_list(items: &[String]) -> String {
    serde_json::to_string(items).expect("strings serialize")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_and_layers() {
        let c = ZenohArgs::default().build().unwrap();
        assert_eq!(c.get_json("mode").unwrap(), "\"peer\"");
        assert_eq!(c.get_json("scouting/multicast/enabled").unwrap(), "false");
        let args = ZenohArgs {
            mode: Some(Mode::Client),
            connect: vec![crate::DEFAULT_ENDPOINT.into()],
            cfg: vec!["scouting/gossip/enabled:false".into()],
            ..ZenohArgs::default()
        };
        let c = args.build().unwrap();
        assert_eq!(c.get_json("mode").unwrap(), "\"client\"");
        assert!(c
            .get_json("connect/endpoints")
            .unwrap()
            .contains(crate::DEFAULT_ENDPOINT));
        assert_eq!(c.get_json("scouting/gossip/enabled").unwrap(), "false");
    }

    #[test]
    fn file_layer() {
        let dir = std::env::temp_dir().join(format!("pfc-zcfg-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("z.json5");
        std::fs::write(
            &path,
            "{ // a comment\n scouting: { gossip: { enabled: false } } }",
        )
        .unwrap();
        let c = ZenohArgs {
            config_file: Some(path.clone()),
            ..ZenohArgs::default()
        }
        .build()
        .unwrap();
        assert_eq!(c.get_json("scouting/multicast/enabled").unwrap(), "false");
        assert_eq!(c.get_json("scouting/gossip/enabled").unwrap(), "false");
        std::fs::write(&path, "{ scouting: { multicast: { enabled: true } } }").unwrap();
        let c = ZenohArgs {
            config_file: Some(path.clone()),
            ..ZenohArgs::default()
        }
        .build()
        .unwrap();
        assert_eq!(c.get_json("scouting/multicast/enabled").unwrap(), "true");
        std::fs::write(&path, "{ not json").unwrap();
        let e = ZenohArgs {
            config_file: Some(path),
            ..ZenohArgs::default()
        }
        .build()
        .unwrap_err();
        assert!(e.to_string().contains("parsing"), "{e}");
    }

    #[test]
    fn low_latency_layer() {
        let get = |args: &ZenohArgs, key: &str| args.build().unwrap().get_json(key).unwrap();
        let ordinary = ZenohArgs::default();
        assert_eq!(get(&ordinary, LOW_LATENCY), "false");
        assert_eq!(get(&ordinary, QOS), "true");
        let low = ZenohArgs {
            low_latency: true,
            ..ZenohArgs::default()
        };
        assert_eq!(get(&low, LOW_LATENCY), "true");
        assert_eq!(get(&low, QOS), "false");
        // A file that says anything of the transport is followed as it stands.
        let dir = std::env::temp_dir().join(format!("pfc-zcfg-ll-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("qos.json5");
        std::fs::write(
            &path,
            "{ transport: { unicast: { qos: { enabled: true } } } }",
        )
        .unwrap();
        let with_file = ZenohArgs {
            config_file: Some(path),
            ..low.clone()
        };
        assert_eq!(get(&with_file, LOW_LATENCY), "false");
        assert_eq!(get(&with_file, QOS), "true");
        // QoS turned back on over the low-latency transport is refused, and says how.
        let clash = ZenohArgs {
            cfg: vec![format!("{QOS}:true")],
            ..low
        };
        let e = clash.build().unwrap_err().to_string();
        assert!(e.contains("--no-low-latency"), "{e}");
    }

    #[test]
    fn bad_overrides() {
        for args in [
            ZenohArgs {
                cfg: vec!["no-colon".into()],
                ..ZenohArgs::default()
            },
            ZenohArgs {
                cfg: vec!["no/such/key:1".into()],
                ..ZenohArgs::default()
            },
            ZenohArgs {
                connect: vec!["nonsense".into()],
                ..ZenohArgs::default()
            },
        ] {
            assert!(args.build().is_err(), "{args:?}");
        }
    }
}
