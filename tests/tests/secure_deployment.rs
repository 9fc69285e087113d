//! The secure deployment of docs/safety.md runs the scenarios.
//!
//! Its steps one by one, with real Zenoh sessions on loopback (explicit tcp endpoints,
//! multicast scouting off, as `deploy/zenoh/` sets them):
//! 1. a dictionary of random passwords for the users `service`, `sim`, `operator` and
//!    `observer` (as `service/tests/access_control.rs` makes it);
//! 2. the router of `pfc router --config deploy/zenoh/router.json5` (the command's own
//!    configuration, `pfc_cli::commands::router::zenoh_config`; here on a free port and with
//!    the test's dictionary), access-control rules on;
//! 3. the service from `deploy/zenoh/client.json5` as user `service`;
//! 4. `pfc-sim wall` from `deploy/zenoh/client.json5` as user `sim`: the lock-step link, its
//!    run request, states, and every scenario change a configuration request through the
//!    router.
//!
//! The run passes with each of its scenario events accepted, and it is the in-process run bit
//! for bit.

use pfc_cli::commands::router::{zenoh_config, RouterArgs};
use pfc_cli::DemoService;
use pfc_service::node::NodeConfig;
use pfc_sim::node::{LinkConfig, ZenohArgs, ZenohCli, ZenohLink};
use pfc_sim::scenario::Scenario;
use pfc_tests::credentials::{deploy, Credentials};
use pfc_tests::identity;
use zenoh::Wait;

/// The layers a deployed `role` uses: `deploy/zenoh/client.json5`, the router's endpoint, and
/// the credentials as the `--cfg "$(auth ROLE)"` of docs/safety.md.
fn role_args(role: &str, endpoint: &str, password: &str) -> ZenohArgs {
    ZenohArgs {
        config_file: Some(deploy("client.json5")),
        connect: vec![endpoint.to_string()],
        cfg: vec![format!(
            "transport/auth/usrpwd:{{user:\"{role}\",password:\"{password}\"}}"
        )],
        ..ZenohArgs::default()
    }
}

#[test]
fn wall_runs_through_the_router_with_the_access_rules_on() {
    let scenario = Scenario::load("wall").unwrap();
    let local = identity::in_process(&scenario);

    let creds = Credentials::new("secure-run");
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let endpoint = format!("tcp/127.0.0.1:{port}");

    // pfc router --config deploy/zenoh/router.json5 (on the test's port and dictionary).
    let router = zenoh_config(RouterArgs {
        zenoh: ZenohCli {
            config: Some(deploy("router.json5")),
            listen: vec![endpoint.clone()],
            cfg: vec![format!(
                "transport/auth/usrpwd/dictionary_file:{}",
                serde_json::to_string(&creds.dictionary).unwrap()
            )],
            ..ZenohCli::default()
        },
    })
    .unwrap();
    let rules: serde_json::Value =
        serde_json::from_str(&router.get_json("access_control/enabled").unwrap()).unwrap();
    assert_eq!(rules, serde_json::Value::Bool(true), "the rules are on");
    let router = zenoh::open(router).wait().expect("the router opens");

    // pfc-service --robot coman23 --config deploy/zenoh/client.json5 --cfg "$(auth service)"
    let (sim, q0, v0) = scenario.build().unwrap();
    let mut config = NodeConfig::new(scenario.controller_model().unwrap(), scenario.stack.clone());
    config.zenoh = role_args("service", &endpoint, creds.password("service"));
    let service = DemoService::start_node(config, endpoint.clone()).expect("the service connects");

    // pfc-sim wall --config deploy/zenoh/client.json5 --cfg "$(auth sim)"
    let keys = service.link_config().keys;
    let mut cfg = LinkConfig::new(keys, role_args("sim", &endpoint, creds.password("sim")));
    cfg.name = format!("pfc-secure-sim-{}", std::process::id());
    let mut link = ZenohLink::connect(cfg, &scenario, &sim, &q0, &v0).expect("the sim connects");
    let remote = identity::record(&scenario, sim, &mut link);
    drop(link);

    let status = service.status().expect("the service answers its status");
    println!(
        "refused events: {:?}; service {:?} {:?}",
        remote.summary.refused_events, status.counters, status.rejected
    );
    assert_eq!(
        status.counters.config_accepted as usize,
        local.applied.len(),
        "every scenario event reached the service and was applied"
    );
    identity::assert_identical("wall through the secure router", &local, &remote);
    service.stop();
    router.close().wait().unwrap();
    let _ = std::fs::remove_dir_all(creds.dictionary.parent().unwrap());
}
