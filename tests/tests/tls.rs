//! The deployment over Zenoh's TLS transport with mutual TLS
//! (`deploy/zenoh/router-tls.json5`, `client-tls.json5`, docs/safety.md, "TLS").
//!
//! Real Zenoh sessions on loopback (explicit `tls/127.0.0.1:PORT` endpoints, multicast
//! scouting off, as the deploy files set them), with certificates made at test time by the
//! committed `scripts/tls/gen_certs.sh` (a CA, the router, one certificate per user, the user
//! its common name), the router of `pfc router --config deploy/zenoh/router-tls.json5` (the
//! command's own configuration, on a free port and the test's certificates) with the
//! access-control rules on, their subjects the certificates' common names:
//! - a client without a certificate, one whose certificate another CA signed, and one that
//!   does not trust the router's CA cannot open a session (`zenoh::open` fails, within 10 s);
//! - clients with the deployment's certificates open theirs, and the rules apply to their
//!   common names: the sim's states reach the service's subscriber, the observer's do not;
//! - a lock-step `wall` run goes through the TLS router (the service from `client-tls.json5`
//!   as `service`, the sim as `sim`), each scenario change accepted, and it is the in-process
//!   run bit for bit; so is the same run through the tcp router of `router.json5` (passwords),
//!   and the two round trips are printed side by side.
//!
//! The round trips, tcp against TLS, alternating (`PFC_TLS_ROUNDS=N` rounds of one tcp and one
//! TLS run, default 1; `PFC_TLS_JSON=FILE` writes the figures and the load average):
//!
//! ```sh
//! PFC_TLS_ROUNDS=5 PFC_TLS_JSON=tls.json \
//!   cargo test --release --workspace --test tls -- --nocapture
//! ```

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use pfc_cli::commands::router::{zenoh_config, RouterArgs};
use pfc_cli::DemoService;
use pfc_service::node::NodeConfig;
use pfc_sim::node::{LinkConfig, ZenohArgs, ZenohCli, ZenohLink};
use pfc_sim::runner::LinkSummary;
use pfc_sim::scenario::Scenario;
use pfc_tests::credentials::{deploy, Credentials};
use pfc_tests::identity::{self, Recorded};
use pfc_tests::procs::free_port;
use pfc_tests::tls::{self, Certs};
use pfc_tests::wait_until;
use zenoh::Wait;

/// One test at a time: the run's round trip is measured.
static SERIAL: Mutex<()> = Mutex::new(());

/// How long a session may take to open, or to fail to.
const OPEN_BOUND: Duration = Duration::from_secs(10);

const USERS: [&str; 4] = ["service", "sim", "operator", "observer"];

/// `pfc router --config deploy/zenoh/<file> --listen <endpoint> --cfg ...`, opened.
fn open_router(file: &str, endpoint: &str, cfg: Vec<String>) -> zenoh::Session {
    let config = zenoh_config(RouterArgs {
        zenoh: ZenohCli {
            config: Some(deploy(file)),
            listen: vec![endpoint.to_string()],
            cfg,
            ..ZenohCli::default()
        },
    })
    .unwrap();
    let rules = config.get_json("access_control/enabled").unwrap();
    assert_eq!(rules, "true", "the rules are on");
    zenoh::open(config).wait().expect("the router opens")
}

/// The TLS router of `router-tls.json5` with `certs`, on `endpoint`.
fn tls_router(certs: &Certs, endpoint: &str) -> zenoh::Session {
    open_router("router-tls.json5", endpoint, certs.router_cfg())
}

/// `deploy/zenoh/client-tls.json5` to `endpoint` with the overrides `cfg`.
fn client_tls(endpoint: &str, cfg: Vec<String>) -> ZenohArgs {
    ZenohArgs {
        config_file: Some(deploy("client-tls.json5")),
        connect: vec![endpoint.to_string()],
        cfg,
        ..ZenohArgs::default()
    }
}

/// Opens a session on `args`, timed; fails the test if it takes longer than [`OPEN_BOUND`].
fn open_timed(what: &str, args: &ZenohArgs) -> zenoh::Result<zenoh::Session> {
    let start = Instant::now();
    let session = zenoh::open(args.build().unwrap()).wait();
    let took = start.elapsed();
    assert!(took < OPEN_BOUND, "{what}: open took {took:?}");
    match &session {
        Ok(_) => println!("{what}: connected in {took:?}"),
        Err(e) => println!("{what}: refused in {took:?}: {e}"),
    }
    session
}

#[test]
fn only_certificates_of_the_deployments_ca_connect() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    // Why a handshake failed: RUST_LOG=zenoh_link_tls=debug (nothing without RUST_LOG).
    zenoh::init_log_from_env_or("off");
    let certs = Certs::generate("connect", &USERS);
    let other = Certs::generate("other-ca", &["sim"]);
    let endpoint = tls::endpoint(free_port());
    let router = tls_router(&certs, &endpoint);

    // Trusts the router's CA, presents no certificate.
    let no_cert = open_timed(
        "no client certificate",
        &client_tls(
            &endpoint,
            vec![
                tls::path_cfg("root_ca_certificate", &certs.file("ca.pem")),
                "transport/link/tls/enable_mtls:false".into(),
            ],
        ),
    );
    // Trusts the router's CA, presents a `sim` certificate of another CA (whose name may even
    // be the same: the CA's is its creation time, to the second).
    let foreign = open_timed(
        "a certificate of another CA",
        &client_tls(&endpoint, tls::client_cfg_across(&certs, &other, "sim")),
    );
    // A good certificate, but the client trusts another CA than the router's: it refuses the
    // router (as it would refuse one impersonating the deployment's).
    let distrusts = open_timed(
        "a router of another CA",
        &client_tls(&endpoint, tls::client_cfg_across(&other, &certs, "sim")),
    );
    // The link fails (the router logs why: "peer sent no certificates", "invalid peer
    // certificate", the client's alert), not the configuration (the files exist: `generate`
    // checks them).
    for (what, session) in [
        ("a client without a certificate", no_cert),
        ("a certificate of another CA", foreign),
        ("a router of another CA", distrusts),
    ] {
        match session {
            Ok(_) => panic!("{what} connected"),
            Err(e) => assert!(
                e.to_string().contains("Unable to connect to any of"),
                "{what}: {e}"
            ),
        }
    }

    // The deployment's certificates connect, and the rules know them by their common names.
    let open = |user: &str| {
        open_timed(user, &client_tls(&endpoint, certs.client_cfg(user)))
            .unwrap_or_else(|e| panic!("{user} cannot connect: {e}"))
    };
    let (service, sim, observer) = (open("service"), open("sim"), open("observer"));
    let key = "pfc/tls-test/state";
    let from = |who: &'static str| {
        let n = Arc::new(AtomicUsize::new(0));
        (n.clone(), move |s: &zenoh::sample::Sample| {
            if s.payload().to_bytes().as_ref() == who.as_bytes() {
                n.fetch_add(1, Ordering::Relaxed);
            }
        })
    };
    let (from_sim, count_sim) = from("sim");
    let (from_observer, count_observer) = from("observer");
    let _subscriber = service
        .declare_subscriber(key)
        .callback(move |s| {
            count_sim(&s);
            count_observer(&s);
        })
        .wait()
        .unwrap();
    // Until the subscription has reached the router, the sim's states go nowhere: publish
    // until 20 arrive, each after one of the observer's (which the router drops at ingress).
    wait_until("20 of the sim's states at the service", OPEN_BOUND, || {
        observer.put(key, "observer").wait().unwrap();
        sim.put(key, "sim").wait().unwrap();
        from_sim.load(Ordering::Relaxed) >= 20
    });
    assert_eq!(
        from_observer.load(Ordering::Relaxed),
        0,
        "the observer's state reached the service"
    );

    for s in [service, sim, observer] {
        s.close().wait().unwrap();
    }
    router.close().wait().unwrap();
}

/// Which of the two deployments.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Transport {
    /// `router.json5` and `client.json5`: tcp, passwords.
    Tcp,
    /// `router-tls.json5` and `client-tls.json5`: TLS, certificates.
    Tls,
}

/// A lock-step `wall` run through the router of `transport` (rules on): the service and the
/// sim each as its user. Asserts it is `local` bit for bit; returns its link summary.
fn run_wall(transport: Transport, scenario: &Scenario, local: &Recorded) -> LinkSummary {
    let port = free_port();
    let creds = Credentials::new("tls-tcp-arm");
    let certs = Certs::generate("wall", &USERS);
    type Role<'a> = Box<dyn Fn(&str) -> ZenohArgs + 'a>;
    let (router, endpoint, role): (_, _, Role<'_>) = match transport {
        Transport::Tcp => {
            let endpoint = format!("tcp/127.0.0.1:{port}");
            let router = open_router(
                "router.json5",
                &endpoint,
                vec![format!(
                    "transport/auth/usrpwd/dictionary_file:{}",
                    serde_json::to_string(&creds.dictionary).unwrap()
                )],
            );
            let (ep, creds) = (endpoint.clone(), &creds);
            let role = move |user: &str| ZenohArgs {
                config_file: Some(deploy("client.json5")),
                connect: vec![ep.clone()],
                cfg: vec![format!(
                    "transport/auth/usrpwd:{{user:\"{user}\",password:\"{}\"}}",
                    creds.password(user)
                )],
                ..ZenohArgs::default()
            };
            (router, endpoint, Box::new(role))
        }
        Transport::Tls => {
            let endpoint = tls::endpoint(port);
            let router = tls_router(&certs, &endpoint);
            let ep = endpoint.clone();
            let certs = &certs;
            let role = move |user: &str| client_tls(&ep, certs.client_cfg(user));
            (router, endpoint, Box::new(role))
        }
    };

    let (sim, q0, v0) = scenario.build().unwrap();
    let mut config = NodeConfig::new(scenario.controller_model().unwrap(), scenario.stack.clone());
    config.zenoh = role("service");
    let service = DemoService::start_node(config, endpoint).expect("the service connects");
    let mut cfg = LinkConfig::new(service.link_config().keys, role("sim"));
    cfg.name = format!("pfc-tls-sim-{}", std::process::id());
    let mut link = ZenohLink::connect(cfg, scenario, &sim, &q0, &v0).expect("the sim connects");
    let remote = identity::record(scenario, sim, &mut link);
    drop(link);

    let status = service.status().expect("the service answers its status");
    assert_eq!(
        status.counters.config_accepted as usize,
        local.applied.len(),
        "{transport:?}: every scenario event reached the service and was applied"
    );
    identity::assert_identical(&format!("wall over {transport:?}"), local, &remote);
    service.stop();
    router.close().wait().unwrap();
    drop(role);
    let _ = std::fs::remove_dir_all(creds.dictionary.parent().unwrap());
    remote.summary.link.expect("a link summary")
}

fn load_average() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .unwrap_or_default()
        .trim()
        .to_string()
}

#[test]
fn wall_runs_over_tls_with_the_certificate_rules_on() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let rounds: usize = std::env::var("PFC_TLS_ROUNDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1)
        .max(1);
    let scenario = Scenario::load("wall").unwrap();
    let local = identity::in_process(&scenario);
    let load_before = load_average();

    let mut runs = Vec::new();
    for round in 0..rounds {
        // Alternate which goes first, so a drift in the machine's load favours neither.
        let order = if round % 2 == 0 {
            [Transport::Tls, Transport::Tcp]
        } else {
            [Transport::Tcp, Transport::Tls]
        };
        for transport in order {
            let link = run_wall(transport, &scenario, &local);
            let rt = link.round_trip_us;
            println!(
                "round {round} {transport:?}: round trip p50 {:.0} µs, p99 {:.0} µs, max {:.0} µs, \
                 loop {:.0} Hz over {} steps",
                rt.p50, rt.p99, rt.max, link.loop_hz, link.torques
            );
            runs.push(serde_json::json!({
                "round": round,
                "transport": format!("{transport:?}").to_lowercase(),
                "round_trip_us": { "p50": rt.p50, "p99": rt.p99, "max": rt.max },
                "loop_hz": link.loop_hz,
                "steps": link.torques,
            }));
        }
    }
    let figures = serde_json::json!({
        "scenario": "wall",
        "mode": "lock_step",
        "rounds": rounds,
        "loadavg_before": load_before,
        "loadavg_after": load_average(),
        "runs": runs,
    });
    println!("{}", serde_json::to_string_pretty(&figures).unwrap());
    if let Ok(path) = std::env::var("PFC_TLS_JSON") {
        std::fs::write(&path, serde_json::to_string_pretty(&figures).unwrap()).unwrap();
    }
}

/// `router-tls.json5` has the rules and policies of `router.json5`, rule for rule; only the
/// subjects name users differently (certificate common names instead of user names).
#[test]
fn the_tls_router_has_the_rules_of_the_tcp_router() {
    let load = |file: &str| {
        let text = std::fs::read_to_string(deploy(file)).unwrap();
        zenoh::Config::from_json5(&text).unwrap_or_else(|e| panic!("{file}: {e}"))
    };
    let (tcp, tls) = (load("router.json5"), load("router-tls.json5"));
    let get = |c: &zenoh::Config, key: &str| -> serde_json::Value {
        serde_json::from_str(&c.get_json(key).unwrap()).unwrap()
    };
    for key in [
        "access_control/enabled",
        "access_control/default_permission",
        "access_control/rules",
        "access_control/policies",
    ] {
        assert_eq!(get(&tcp, key), get(&tls, key), "{key}");
    }
    let subjects = |c: &zenoh::Config, by: &str| -> Vec<(String, serde_json::Value)> {
        let s = get(c, "access_control/subjects");
        s.as_array()
            .unwrap()
            .iter()
            .map(|s| (s["id"].as_str().unwrap().to_string(), s[by].clone()))
            .collect()
    };
    assert_eq!(
        subjects(&tcp, "usernames"),
        subjects(&tls, "cert_common_names")
    );
    assert_eq!(get(&tls, "transport/link/tls/enable_mtls"), true);
    assert_eq!(
        get(&tls, "transport/link/protocols"),
        serde_json::json!(["tls"])
    );
}
