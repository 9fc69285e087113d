#!/usr/bin/env python3
"""Set a contact row's force target on a running pfc-service, with PyPI's eclipse-zenoh and
plain JSON: any Zenoh client can drive the service.

    python3 -m venv /var/tmp/pfc-venv-zenoh
    /var/tmp/pfc-venv-zenoh/bin/pip install eclipse-zenoh==1.10.2
    /var/tmp/pfc-venv-zenoh/bin/python examples/python/set_force.py \
        --connect tcp/127.0.0.1:7447 --contact r_foot --row 2 --target 140 --duration 1

Prints the service's reply (a ConfigReply) and its health; exits 0 if the change was
accepted, 1 if it was refused (the reply says why), 2 if no service answered.
"""

import argparse
import json
import os
import sys
import time

import zenoh

PROTOCOL_VERSION = 1


def wait_for_service(session, prefix, timeout):
    """Waits until the service's liveliness token is visible (its queryables are then known)."""
    deadline = time.time() + timeout
    while time.time() < deadline:
        replies = session.liveliness().get(f"{prefix}/alive/service", timeout=0.25)
        if any(r.ok is not None for r in replies):
            return True
        time.sleep(0.05)
    return False


def query(session, key, payload, timeout):
    """The first reply's JSON on `key`, or None."""
    for reply in session.get(key, payload=payload, timeout=timeout):
        if reply.ok is not None:
            return json.loads(reply.ok.payload.to_string())
        print(f"error reply on {key}: {reply.err.payload.to_string()}", file=sys.stderr)
    return None


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--connect", default="tcp/127.0.0.1:7447", help="Zenoh endpoint of the service")
    p.add_argument("--prefix", default="pfc/coman23", help="key prefix of the service")
    p.add_argument("--contact", default="r_foot", help="contact name in the stack")
    p.add_argument("--row", type=int, default=2, help="row within the contact")
    p.add_argument("--target", type=float, default=140.0, help="force target, N")
    p.add_argument("--duration", type=float, default=1.0, help="ramp time, s")
    p.add_argument("--timeout", type=float, default=3.0, help="seconds to wait for the service")
    args = p.parse_args()

    conf = zenoh.Config()
    conf.insert_json5("mode", '"peer"')
    conf.insert_json5("scouting/multicast/enabled", "false")
    conf.insert_json5("connect/endpoints", json.dumps([args.connect]))
    with zenoh.open(conf) as session:
        if not wait_for_service(session, args.prefix, args.timeout):
            print(f"no pfc-service alive under {args.prefix} at {args.connect}", file=sys.stderr)
            return 2
        request = {
            "version": PROTOCOL_VERSION,
            "client": f"python-{os.getpid()}",
            "id": 1,
            "changes": [
                {
                    "op": "set_force",
                    "contact": args.contact,
                    "row": args.row,
                    "target": args.target,
                    "duration": args.duration,
                }
            ],
        }
        reply = query(session, f"{args.prefix}/config", json.dumps(request), args.timeout)
        if reply is None:
            print("no reply from the service", file=sys.stderr)
            return 2
        print(json.dumps(reply))
        status = query(session, f"{args.prefix}/status", None, args.timeout)
        if status is not None:
            print(f"health: {status['health']}, generation {status['generation']}, "
                  f"states {status['counters']['states']}")
        return 0 if reply["accepted"] else 1


if __name__ == "__main__":
    sys.exit(main())
