"""The plant's side of pfc's Zenoh protocol, version 1 (docs/protocol.md; the messages are in
proto/src/messages/, the keys in proto/src/keys.rs): a run request, states out, torques and
diagnostics in, configuration requests for the scenario's events, a liveliness token."""

import json
import os
import queue
import time

import zenoh

PROTOCOL_VERSION = 1


def encode(msg):
    # JSON has no NaN or infinity: the service refuses them, so refuse them here first.
    return json.dumps(msg, allow_nan=False, separators=(",", ":")).encode()


def zenoh_config(connect, listen, mode, low_latency=True):
    """The session's configuration. `low_latency` asks for zenoh's low-latency transport (QoS
    off, as zenoh requires), as pfc-service does by default (pfc_net::ZenohArgs::low_latency):
    a link is on it only when both ends ask for it."""
    conf = zenoh.Config()
    conf.insert_json5("mode", json.dumps(mode))
    conf.insert_json5("connect/endpoints", json.dumps(connect))
    conf.insert_json5("listen/endpoints", json.dumps(listen))
    conf.insert_json5("scouting/multicast/enabled", "false")
    if low_latency:
        conf.insert_json5("transport/unicast/lowlatency", "true")
        conf.insert_json5("transport/unicast/qos/enabled", "false")
    return conf


class LinkError(Exception):
    pass


class Link:
    """A session to one pfc-service under `prefix`."""

    def __init__(self, prefix, connect, listen=(), mode="peer", name=None, request_timeout=5.0, low_latency=True):
        self.prefix = prefix
        self.name = name or f"pfc-mujoco-{os.getpid()}"
        self.request_timeout = request_timeout
        self.run_token = None
        self.session = zenoh.open(zenoh_config(list(connect), list(listen), mode, low_latency))
        self.torques = queue.Queue()
        self.diagnostics = queue.Queue()
        self._subs = [
            self.session.declare_subscriber(self.key("torque"), lambda s: self.torques.put(s.payload.to_bytes())),
            self.session.declare_subscriber(
                self.key("diagnostics"), lambda s: self.diagnostics.put(s.payload.to_bytes())
            ),
        ]
        self.state_pub = self.session.declare_publisher(
            self.key("state"),
            congestion_control=zenoh.CongestionControl.BLOCK,
            priority=zenoh.Priority.REAL_TIME,
            express=True,
        )
        self.events_pub = self.session.declare_publisher(self.key("events"))
        self.token = self.session.liveliness().declare_token(self.key("alive/sim"))
        self.next_id = 1
        # The newest torque with status ok seen by `wait`, on time or not.
        self.latest_ok = None

    def key(self, suffix):
        return f"{self.prefix}/{suffix}"

    def close(self):
        self.token.undeclare()
        self.session.close()

    def wait_for_service(self, timeout):
        start = time.monotonic()
        while time.monotonic() - start < timeout:
            for reply in self.session.liveliness().get(self.key("alive/service"), timeout=0.25):
                if reply.ok is not None:
                    return
            time.sleep(0.05)
        raise LinkError(f"no pfc-service under '{self.prefix}' within {timeout} s (no alive/service token)")

    def _matching(self):
        try:
            return bool(self.state_pub.matching_status.matching)
        except AttributeError:  # an eclipse-zenoh without matching status: assume it is there
            return True

    def start_run(self, robot, q, v, stack, timeout):
        """Sends RunRequest until it is accepted with the subscribers seen both ways."""
        request = encode(
            {
                "version": PROTOCOL_VERSION,
                "sim": self.name,
                "robot": robot,
                "nq": len(q),
                "nv": len(v),
                "stack": stack,
                "diagnostics_every": 1,
                "t": 0.0,
                "q": list(map(float, q)),
                "v": list(map(float, v)),
            }
        )
        start = time.monotonic()
        while time.monotonic() - start < timeout:
            for reply in self.session.get(self.key("run"), payload=request, timeout=self.request_timeout):
                if reply.ok is None:
                    raise LinkError(f"run refused: {reply.err.payload.to_bytes().decode(errors='replace')}")
                r = json.loads(reply.ok.payload.to_bytes())
                if not r["accepted"]:
                    raise LinkError(f"run refused: {r.get('error')}")
                # The run's token goes into every state and request (the service ignores
                # states without it once a run is started).
                self.run_token = r.get("token")
                if r["subscribed"] and self._matching():
                    return r
            time.sleep(0.01)
        raise LinkError("the run was not accepted with our subscribers seen")

    def publish_state(self, seq, t, q, v, wrenches):
        msg = {
            "version": PROTOCOL_VERSION,
            "seq": seq,
            "t": t,
            "q": q,
            "v": v,
            "wrenches": wrenches,
            "stamp_us": time.time_ns() // 1000,
        }
        if self.run_token is not None:
            msg["token"] = self.run_token
        self.state_pub.put(encode(msg))
        return msg["stamp_us"]

    def wait(self, q, seq, deadline):
        """The message of `seq` from queue `q` (older ones dropped, a newer one returned), or
        None at `deadline` (monotonic s)."""
        while True:
            left = deadline - time.monotonic()
            try:
                # Past the deadline, still take what has arrived (a late loop must see it).
                m = json.loads(q.get(timeout=left) if left > 0 else q.get_nowait())
            except queue.Empty:
                return None
            if m.get("status") == "ok" and (self.latest_ok is None or m["seq"] > self.latest_ok["seq"]):
                self.latest_ok = m
            if m["seq"] >= seq:
                return m

    def latest(self, q):
        """The newest message waiting in `q`, without waiting."""
        m = None
        while True:
            try:
                m = q.get_nowait()
            except queue.Empty:
                return None if m is None else json.loads(m)

    def configure(self, change, t):
        """One ConfigRequest with `change` at sim time `t`: None when accepted, else why not."""
        request = {
            "version": PROTOCOL_VERSION,
            "client": self.name,
            "id": self.next_id,
            "changes": [change],
            "t": t,
        }
        if self.run_token is not None:
            request["token"] = self.run_token
        self.next_id += 1
        what = json.dumps(change, separators=(",", ":"))
        error = None
        replies = list(self.session.get(self.key("config"), payload=encode(request), timeout=self.request_timeout))
        if not replies:
            error = f"no reply within {self.request_timeout} s"
        elif replies[0].ok is None:
            error = replies[0].err.payload.to_bytes().decode(errors="replace")
        else:
            r = json.loads(replies[0].ok.payload.to_bytes())
            if not r["accepted"]:
                error = r.get("error") or "refused"
        text = f"{what}: accepted" if error is None else f"{what}: refused: {error}"
        self.events_pub.put(encode({"version": PROTOCOL_VERSION, "t": t, "source": self.name, "text": text}))
        return error
