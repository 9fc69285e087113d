//! The distributed setup on one machine: a router, and the service, the sim and a client as
//! separate processes in Zenoh client mode, so they reach each other only through the router.

use std::time::Duration;

use pfc_tests::procs::{endpoint, free_port, run, wait_listening, Procs};

#[test]
fn service_sim_and_client_through_a_router() {
    let port = free_port();
    let router_ep = endpoint(port);
    // Every process's log is in any failure's message.
    let mut procs = Procs::new();
    procs.spawn("pfc", &["router", "--listen", &router_ep]);
    // Client-mode sessions give up at once when no router is there yet.
    wait_listening(port);
    let client = ["--mode", "client", "--connect", router_ep.as_str()];
    procs.spawn("pfc-service", &client);

    let json = std::env::temp_dir().join(format!("pfc-distributed-{}.json", std::process::id()));
    let json_s = json.to_str().unwrap();
    let mut sim_args = vec!["wall", "--json", json_s];
    sim_args.extend(client);
    let sim = procs.spawn("pfc-sim", &sim_args);
    procs.wait_success(sim, Duration::from_secs(120));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let _ = std::fs::remove_file(&json);
    assert_eq!(summary["passed"], true);
    assert_eq!(summary["link"]["mode"], "lock_step");
    assert_eq!(summary["link"]["torques"], 11000);
    assert!(summary["force_rmse_n"].as_f64().unwrap() < 0.01);

    // A client through the router sees the run the service served.
    let mut args = vec!["status", "--json"];
    args.extend(client);
    let out = run("pfc", &args);
    assert!(
        out.status.success(),
        "pfc status failed:\n{}\n{}",
        String::from_utf8_lossy(&out.stderr),
        procs.logs()
    );
    let st: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(st["counters"]["runs"], 1);
    assert_eq!(st["counters"]["torques"], 11000);
    assert_eq!(st["last_state"]["seq"], 10999);
}
