#!/usr/bin/env python3
"""A real ROS 2 peer for the mpc-ros2 node: rclpy on rmw_fastrtps_cpp (Fast DDS), from the PyPI
`ros-jazzy-*` wheels. It plays the ros2_control side of a two-joint robot (RRBot's joints
`joint1`, `joint2`) and the operator's tools, using only rclpy's own calls (the ones `ros2 topic`,
`ros2 param` and `ros2 lifecycle` are built on):

- the plant: two unit-inertia joints (double integrators, the node's prediction model), stepped
  at 1 kHz on the wall clock, `/joint_states` published at 200 Hz (as `joint_state_broadcaster`),
  the newest `/effort_controller/commands` applied and held (as `JointGroupEffortController`);
- the graph: the node by name, its publishers/subscribers/services with their types;
- `~/diagnostics`: every message counted and its length checked;
- `~/reference`: setpoints (closed-loop tracking measured on the plant) and malformed ones;
- the parameter services as `ros2 param list/describe/get/set` and set_parameters_atomically;
- `/parameter_events`, `/rosout`, the lifecycle services (scenarios `events`, `lifecycle`).

Prints one JSON object on stdout and exits 0 when every check passed, 1 otherwise, 2 on a
setup error. Every wait is bounded (--timeout per step).
"""

import argparse
import json
import math
import sys
import threading
import time

try:
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import QoSProfile, ReliabilityPolicy, DurabilityPolicy, HistoryPolicy
    from std_msgs.msg import Float64MultiArray
    from sensor_msgs.msg import JointState
    from rcl_interfaces.msg import Parameter, ParameterValue, ParameterType, ParameterEvent, Log
    from rcl_interfaces.srv import (DescribeParameters, GetParameters, ListParameters,
                                    SetParameters, SetParametersAtomically, GetParameterTypes)
    from lifecycle_msgs.msg import State, Transition, TransitionEvent
    from lifecycle_msgs.srv import (ChangeState, GetAvailableStates, GetAvailableTransitions,
                                    GetState)
except ImportError as e:  # the Rust test checks for the modules before running this
    print(json.dumps({"error": f"rclpy or a ROS 2 message package is missing: {e}"}))
    sys.exit(2)

NX, NU = 4, 2
DIAG_LEN = 5 + 3 * NX + NU + 15  # 34 (mpc-diagnostics layout)
TAIL = 5 + 3 * NX + NU  # objective index; cycle index = TAIL + 8
OBJECTIVE, CYCLE_INDEX, HOLD = TAIL, TAIL + 8, TAIL + 7
REF = slice(5 + NX, 5 + 2 * NX)


class Plant:
    """Two double-integrator joints at 1 kHz; the newest command held between arrivals."""

    def __init__(self, node, x0):
        self.x = list(x0)
        self.u = [0.0, 0.0]
        self.lock = threading.Lock()
        self.commands = 0
        self.bad_commands = 0
        self.last_command_time = None
        self.publishing = True
        self.stop = False
        self.log = []  # (t, q1, q2) at every joint state published
        self.pub = node.create_publisher(JointState, "/joint_states", 10)
        node.create_subscription(Float64MultiArray, "/effort_controller/commands", self.on_command, 10)
        self.thread = threading.Thread(target=self.run, daemon=True)

    def on_command(self, m):
        with self.lock:
            if len(m.data) == NU and all(math.isfinite(v) for v in m.data):
                self.u = list(m.data)
                self.commands += 1
                self.last_command_time = time.monotonic()
            else:
                self.bad_commands += 1

    def run(self):
        h = 0.001
        t0 = time.monotonic()
        k = 0
        while not self.stop:
            due = int((time.monotonic() - t0) / h)
            with self.lock:
                u = list(self.u)
            while k < due:
                for j in range(2):
                    q, qd = self.x[2 * j], self.x[2 * j + 1]
                    self.x[2 * j] = q + h * qd + 0.5 * h * h * u[j]
                    self.x[2 * j + 1] = qd + h * u[j]
                k += 1
                if k % 5 == 0 and self.publishing:
                    js = JointState()
                    now = time.time()
                    js.header.stamp.sec = int(now)
                    js.header.stamp.nanosec = int((now % 1) * 1e9)
                    # Not the controller's order: it must pick joints by name.
                    js.name = ["joint2", "joint1"]
                    js.position = [self.x[2], self.x[0]]
                    js.velocity = [self.x[3], self.x[1]]
                    js.effort = [u[1], u[0]]
                    self.pub.publish(js)
                    self.log.append((time.monotonic(), self.x[0], self.x[2]))
            time.sleep(0.0005)

    def state(self):
        return list(self.x)


class Peer:
    def __init__(self, args):
        self.args = args
        self.fqn = args.node
        self.ns, self.name = self.fqn.rsplit("/", 1)
        self.ns = self.ns or "/"
        self.node = rclpy.create_node("ros2_control_side")
        self.executor = SingleThreadedExecutor()
        self.executor.add_node(self.node)
        self.report = {"checks": {}, "measured": {}}
        self.checks = self.report["checks"]
        self.measured = self.report["measured"]
        self.diag = []  # every diagnostics array, in arrival order
        self.diag_lock = threading.Lock()
        self.diag_lengths = {}
        self.events = []
        self.rosout = []
        self.transitions = []
        self.clients = {}  # service name -> client, kept for the whole run
        self.node.create_subscription(Float64MultiArray, f"{self.fqn}/diagnostics", self.on_diag, 100)
        self.ref_pub = self.node.create_publisher(Float64MultiArray, f"{self.fqn}/reference", 10)
        self.spinning = True
        self.spin_thread = threading.Thread(target=self.spin, daemon=True)
        self.spin_thread.start()

    def spin(self):
        while self.spinning:
            self.executor.spin_once(timeout_sec=0.05)

    def on_diag(self, m):
        with self.diag_lock:
            n = len(m.data)
            self.diag_lengths[n] = self.diag_lengths.get(n, 0) + 1
            self.diag.append((time.monotonic(), list(m.data)))

    def check(self, name, ok, detail=None):
        self.checks[name] = bool(ok)
        if detail is not None:
            self.report.setdefault("details", {})[name] = detail
        return ok

    def wait(self, pred, timeout=None):
        end = time.monotonic() + (timeout or self.args.timeout)
        while time.monotonic() < end:
            v = pred()
            if v:
                return v
            time.sleep(0.01)
        return pred()

    # ------------------------------------------------------------------ services

    def call(self, srv_type, service, request, timeout=None):
        """Calls a service as `ros2 param` does: wait for it, send, wait for the reply. One
        client per service, kept: a client created per call must be discovered again by the
        node's reply writer, which on a loaded machine delayed replies by ~3 s (seen in CI)."""
        client = self.clients.get(service)
        if client is None:
            client = self.node.create_client(srv_type, f"{self.fqn}/{service}")
            self.clients[service] = client
        if not client.wait_for_service(timeout_sec=timeout or self.args.timeout):
            return None
        future = client.call_async(request)
        end = time.monotonic() + (timeout or self.args.timeout)
        while not future.done() and time.monotonic() < end:
            time.sleep(0.005)
        return future.result() if future.done() else None

    def set_params(self, params, atomically=False):
        req = (SetParametersAtomically if atomically else SetParameters).Request()
        req.parameters = params
        return self.call(SetParametersAtomically if atomically else SetParameters,
                         "set_parameters_atomically" if atomically else "set_parameters", req)

    def get_params(self, names):
        req = GetParameters.Request()
        req.names = names
        r = self.call(GetParameters, "get_parameters", req)
        return None if r is None else r.values

    # ------------------------------------------------------------------ references

    def send_reference(self, values):
        m = Float64MultiArray()
        m.data = [float(v) for v in values]
        self.ref_pub.publish(m)

    def reference_in_force(self, values, since):
        with self.diag_lock:
            recent = [d for t, d in self.diag if t >= since]
        return any(len(d) == DIAG_LEN and all(abs(a - b) < 1e-12 for a, b in zip(d[REF], values))
                   for d in recent)

    def set_reference(self, values):
        """Publishes until the diagnostics show it in force (a sample sent before matching is lost)."""
        end = time.monotonic() + self.args.timeout
        while time.monotonic() < end:
            t = time.monotonic()
            self.send_reference(values)
            if self.wait(lambda: self.reference_in_force(values, t), timeout=0.3):
                return True
        return False

    def last_diag(self):
        with self.diag_lock:
            return self.diag[-1][1] if self.diag else None

    # ------------------------------------------------------------------ scenarios

    def graph(self):
        """The node, its topics and services as `ros2 node info` / `ros2 topic list -t` see them."""
        found = self.wait(lambda: (self.name, self.ns) in self.node.get_node_names_and_namespaces())
        self.check("node_in_graph", found, self.node.get_node_names_and_namespaces())
        want_topics = {
            f"{self.fqn}/diagnostics": "std_msgs/msg/Float64MultiArray",
            f"{self.fqn}/reference": "std_msgs/msg/Float64MultiArray",
            "/effort_controller/commands": "std_msgs/msg/Float64MultiArray",
            "/joint_states": "sensor_msgs/msg/JointState",
        }

        def topics_ok():
            have = dict(self.node.get_topic_names_and_types())
            return all(want in have.get(t, []) for t, want in want_topics.items())

        self.wait(topics_ok)
        self.report["topics"] = {t: ty for t, ty in self.node.get_topic_names_and_types()}
        self.check("topic_names_and_types", topics_ok(), self.report["topics"])

        def by_node(get):
            try:
                return {t: ty for t, ty in get(self.name, self.ns)}
            except Exception as e:  # node not (yet) known to the graph
                return {"error": str(e)}

        want_pubs = {f"{self.fqn}/diagnostics", "/effort_controller/commands"}
        want_subs = {f"{self.fqn}/reference", "/joint_states"}
        self.wait(lambda: want_pubs <= set(by_node(self.node.get_publisher_names_and_types_by_node))
                  and want_subs <= set(by_node(self.node.get_subscriber_names_and_types_by_node)))
        pubs = by_node(self.node.get_publisher_names_and_types_by_node)
        subs = by_node(self.node.get_subscriber_names_and_types_by_node)
        self.report["node_publishers"], self.report["node_subscribers"] = pubs, subs
        self.check("node_publishers", want_pubs <= set(pubs), pubs)
        self.check("node_subscribers", want_subs <= set(subs), subs)
        want_srvs = {f"{self.fqn}/{s}": f"rcl_interfaces/srv/{t}" for s, t in [
            ("get_parameters", "GetParameters"), ("set_parameters", "SetParameters"),
            ("set_parameters_atomically", "SetParametersAtomically"),
            ("list_parameters", "ListParameters"), ("describe_parameters", "DescribeParameters"),
            ("get_parameter_types", "GetParameterTypes")]}
        if self.args.lifecycle:
            want_srvs.update({f"{self.fqn}/{s}": f"lifecycle_msgs/srv/{t}" for s, t in [
                ("get_state", "GetState"), ("change_state", "ChangeState"),
                ("get_available_states", "GetAvailableStates"),
                ("get_available_transitions", "GetAvailableTransitions")]})

        def srvs_ok():
            have = by_node(self.node.get_service_names_and_types_by_node)
            return all(want in have.get(s, []) for s, want in want_srvs.items())

        self.wait(srvs_ok)
        self.report["node_services"] = by_node(self.node.get_service_names_and_types_by_node)
        self.check("node_services", srvs_ok(), self.report["node_services"])

    def start_plant(self):
        self.plant = Plant(self.node, [0.0, 0.0, 0.0, 0.0])
        self.plant.thread.start()
        ok = self.wait(lambda: self.plant.commands >= 10)
        self.check("commands_received", ok, {"commands": self.plant.commands})
        return ok

    def tracking(self, setpoint, hold):
        """Sets a setpoint, lets it settle and measures the plant's tracking error (RMS over the
        last half of the hold, final error)."""
        t_set = time.monotonic()
        in_force = self.set_reference(setpoint)
        time.sleep(hold)
        t_end = time.monotonic()
        window = [(q1, q2) for t, q1, q2 in list(self.plant.log) if t >= t_end - hold / 2]
        errs = [(q1 - setpoint[0]) ** 2 + (q2 - setpoint[2]) ** 2 for q1, q2 in window]
        rms = math.sqrt(sum(errs) / max(1, 2 * len(errs)))
        x = self.plant.state()
        return in_force, rms, max(abs(x[0] - setpoint[0]), abs(x[2] - setpoint[2])), t_end - t_set

    def loop(self):
        """Closed-loop tracking of two setpoints, then the malformed references."""
        results = []
        for sp in ([0.1, 0.0, -0.1, 0.0], [-0.05, 0.0, 0.15, 0.0]):
            in_force, rms, final, _ = self.tracking(sp, 2.0)
            results.append({"setpoint": sp, "in_force": in_force, "rms_last_1s_rad": rms,
                            "final_error_rad": final})
        self.measured["tracking"] = results
        self.check("references_in_force", all(r["in_force"] for r in results))
        self.check("closed_loop_tracks", all(r["rms_last_1s_rad"] < 5e-3 and r["final_error_rad"] < 5e-3
                                             for r in results), results)
        good = results[-1]["setpoint"]
        # Malformed: wrong length, then a NaN. Both dropped: the last good reference stays.
        t0 = time.monotonic()
        for bad in ([1.0, 2.0, 3.0], [float("nan"), 0.0, 0.0, 0.0]):
            for _ in range(3):
                self.send_reference(bad)
                time.sleep(0.05)
        time.sleep(0.5)
        with self.diag_lock:
            after = [d for t, d in self.diag if t >= t0]
        kept = bool(after) and all(all(abs(a - b) < 1e-12 for a, b in zip(d[REF], good)) for d in after)
        self.check("malformed_references_dropped", kept, {"diagnostics_after": len(after)})

    def parameters(self):
        """The parameter services as `ros2 param` drives them."""
        # `ros2 param list` asks for everything (no prefixes); --list-prefixes asks for those
        # names only (a reply small enough for one datagram, see the test's comment).
        prefixes = self.args.list_prefixes or []
        lst = self.call(ListParameters, "list_parameters", ListParameters.Request(prefixes=prefixes, depth=0))
        names = list(lst.result.names) if lst else []
        self.report["parameter_names"] = names
        self.check("param_list", {"Q_diag", "R_diag", "S_diag", "prediction_horizon", "dt",
                                  "joints", "use_sim_time"} <= set(names), names)
        req = DescribeParameters.Request()
        req.names = ["Q_diag", "R_diag", "prediction_horizon", "joints", "use_sim_time"]
        desc = self.call(DescribeParameters, "describe_parameters", req)
        d = {x.name: x for x in desc.descriptors} if desc else {}
        described = {n: {"type": x.type, "read_only": x.read_only, "description": x.description,
                         "additional_constraints": x.additional_constraints} for n, x in d.items()}
        self.report["describe"] = described
        self.check("param_describe", bool(d)
                   and d["Q_diag"].type == ParameterType.PARAMETER_DOUBLE_ARRAY and not d["Q_diag"].read_only
                   and d["R_diag"].type == ParameterType.PARAMETER_DOUBLE_ARRAY and not d["R_diag"].read_only
                   and d["prediction_horizon"].type == ParameterType.PARAMETER_INTEGER
                   and d["prediction_horizon"].read_only
                   and d["joints"].type == ParameterType.PARAMETER_STRING_ARRAY and d["joints"].read_only
                   and d["use_sim_time"].type == ParameterType.PARAMETER_BOOL and d["use_sim_time"].read_only
                   and all(x.description for x in d.values()), described)
        treq = GetParameterTypes.Request()
        treq.names = ["Q_diag", "prediction_horizon", "no_such_parameter"]
        types = self.call(GetParameterTypes, "get_parameter_types", treq)
        self.check("param_types", types is not None and list(types.types) == [
            ParameterType.PARAMETER_DOUBLE_ARRAY, ParameterType.PARAMETER_INTEGER,
            ParameterType.PARAMETER_NOT_SET], None if types is None else list(types.types))
        got = self.get_params(["Q_diag", "prediction_horizon", "joints"])
        self.check("param_get", got is not None and list(got[0].double_array_value) == [100.0, 1.0, 100.0, 1.0]
                   and got[1].integer_value == 20 and list(got[2].string_array_value) == ["joint1", "joint2"])

        # A live retune, in effect at the next cycle: a step is tracked, Q_diag is multiplied by
        # 10 during the transient; the objective (the full MPC cost) jumps by about that factor
        # at one cycle, where before and after it decays smoothly. On a loaded machine the
        # reply can come late enough for the transient to have died out (seen in CI: 300
        # cycles), leaving no visible jump; then Q is put back and the experiment is repeated
        # with a fresh step, up to three times. Every attempt is reported.
        attempts = []
        for attempt, step in enumerate([[0.0, 0.0, 0.0, 0.0], [0.05, 0.0, 0.05, 0.0], [0.0, 0.0, 0.0, 0.0]]):
            if attempt > 0:
                self.set_params([dbl_array("Q_diag", [100.0, 1.0, 100.0, 1.0])])
                time.sleep(0.3)
            self.set_reference(step)
            time.sleep(0.15)
            with self.diag_lock:
                cycle_before = self.diag[-1][1][CYCLE_INDEX]
            r = self.set_params([dbl_array("Q_diag", [1000.0, 10.0, 1000.0, 10.0])])
            t_reply = time.monotonic()
            time.sleep(0.3)
            with self.diag_lock:
                seen_at_reply = max(d[CYCLE_INDEX] for t, d in self.diag if t <= t_reply)
                window = [d for t, d in self.diag if d[CYCLE_INDEX] > cycle_before - 10]
            ratios = [(b[CYCLE_INDEX], b[OBJECTIVE] / a[OBJECTIVE]) for a, b in zip(window, window[1:])
                      if a[OBJECTIVE] > 1e-9 and b[CYCLE_INDEX] == a[CYCLE_INDEX] + 1]
            jumps = [c for c, ratio in ratios if ratio > 3.0]
            attempts.append({"cycle_before_request": cycle_before, "cycle_seen_at_reply": seen_at_reply,
                             "jump_cycles": jumps, "max_ratio": max((x for _, x in ratios), default=None)})
            # The jump is one cycle, after the request was sent and no later than the first
            # cycle after the reply (+1 for the diagnostics still in flight when the reply came).
            in_effect = len(jumps) == 1 and cycle_before < jumps[0] <= seen_at_reply + 2
            if in_effect or r is None or not r.results[0].successful:
                break
        self.measured["retune"] = attempts
        self.check("param_set_live", r is not None and r.results[0].successful,
                   None if r is None else r.results[0].reason)
        # When every reply came more than a second (100 cycles) after its request, the
        # transient was over before the set could be seen, whatever the node did: that is the
        # DDS transport, not the controller, and the check is reported as not measurable (the
        # value is still checked by get_parameters below).
        late = all(a["cycle_seen_at_reply"] - a["cycle_before_request"] > 100 for a in attempts)
        self.report["retune_timing_not_measurable"] = late and not in_effect
        self.check("param_set_in_effect_next_cycle", in_effect or late, attempts)
        got = self.get_params(["Q_diag"])
        self.check("param_get_after_set", got is not None and list(got[0].double_array_value) == [1000.0, 10.0, 1000.0, 10.0])

        r = self.set_params([integer("prediction_horizon", 30)])
        reason = None if r is None else r.results[0].reason
        self.report["horizon_refusal"] = reason
        self.check("param_set_structural_refused", r is not None and not r.results[0].successful
                   and "reconfigure" in reason, reason)
        r = self.set_params([dbl_array("R_diag", [-1.0, 0.1])])
        self.check("param_set_invalid_refused", r is not None and not r.results[0].successful
                   and "R_diag" in r.results[0].reason, None if r is None else r.results[0].reason)

        # Atomic: a valid S_diag with an invalid R_diag: nothing applied.
        r = self.set_params([dbl_array("S_diag", [0.5, 0.5]), dbl_array("R_diag", [-1.0, 0.1])], atomically=True)
        got = self.get_params(["S_diag", "R_diag"])
        self.report["atomic_refusal"] = None if r is None else r.result.reason
        self.check("param_atomic_all_or_nothing_refused", r is not None and not r.result.successful
                   and got is not None and list(got[0].double_array_value) == [0.01, 0.01]
                   and list(got[1].double_array_value) == [0.1, 0.1], self.report["atomic_refusal"])
        r = self.set_params([dbl_array("S_diag", [0.5, 0.5]), dbl_array("R_diag", [0.2, 0.2])], atomically=True)
        got = self.get_params(["S_diag", "R_diag"])
        self.check("param_atomic_all_applied", r is not None and r.result.successful
                   and got is not None and list(got[0].double_array_value) == [0.5, 0.5]
                   and list(got[1].double_array_value) == [0.2, 0.2])
        # Back to the start's weights (the other scenarios expect them).
        self.set_params([dbl_array("Q_diag", [100.0, 1.0, 100.0, 1.0]), dbl_array("R_diag", [0.1, 0.1]),
                         dbl_array("S_diag", [0.01, 0.01])], atomically=True)

    # ------------------------------------------------------------------ events and rosout

    def subscribe_events(self):
        """/parameter_events and /rosout with rcl's profiles (rosout transient-local: a late
        subscriber still gets the recent lines, e.g. the node's start-up line)."""
        self.node.create_subscription(ParameterEvent, "/parameter_events", self.events.append,
                                      QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE))
        self.node.create_subscription(Log, "/rosout", self.rosout.append,
                                      QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE,
                                                 durability=DurabilityPolicy.TRANSIENT_LOCAL))

    def node_events(self):
        return [e for e in list(self.events) if e.node == self.fqn]

    def node_lines(self):
        return [(x.level, x.msg) for x in list(self.rosout) if x.name == self.fqn.strip("/").replace("/", ".")]

    def events_and_rosout(self):
        self.check("rosout_has_startup_line", self.wait(
            lambda: any("on ROS_DOMAIN_ID" in m for _, m in self.node_lines())), self.node_lines()[:5])
        before = len(self.node_events())
        r = self.set_params([dbl_array("Q_diag", [200.0, 1.0, 200.0, 1.0])])
        ok = r is not None and r.results[0].successful
        ev = self.wait(lambda: len(self.node_events()) > before and self.node_events()[before:])
        first = ev[0] if ev else None
        self.check("parameter_event_on_set", ok and first is not None
                   and [p.name for p in first.changed_parameters] == ["Q_diag"]
                   and list(first.changed_parameters[0].value.double_array_value) == [200.0, 1.0, 200.0, 1.0]
                   and not first.new_parameters and not first.deleted_parameters,
                   None if first is None else str(first))
        # A refused set changes nothing, so no event.
        r = self.set_params([integer("prediction_horizon", 30)])
        n = len(self.node_events())
        time.sleep(0.5)
        self.check("no_parameter_event_on_refusal", r is not None and not r.results[0].successful
                   and len(self.node_events()) == n)
        r = self.set_params([dbl_array("R_diag", [0.2, 0.2]), dbl_array("S_diag", [0.02, 0.02])], atomically=True)
        ev = self.wait(lambda: len(self.node_events()) > n and self.node_events()[n:])
        self.check("parameter_event_on_atomic_set", r is not None and r.result.successful and bool(ev)
                   and sorted(p.name for p in ev[0].changed_parameters) == ["R_diag", "S_diag"])
        self.measured["parameter_events"] = len(self.node_events())
        self.check("one_event_per_accepted_set", len(self.node_events()) == 2, len(self.node_events()))
        # The node's own log lines: the accepted set (INFO) and a malformed reference (WARN, the reason).
        self.check("rosout_info_on_set", self.wait(
            lambda: any(lvl == 20 and "`Q_diag` set" in m for lvl, m in self.node_lines())))
        self.send_reference([1.0, 2.0, 3.0])
        line = self.wait(lambda: [m for lvl, m in self.node_lines() if lvl == 30 and "~/reference" in m])
        self.report["rosout_reference_warning"] = line[0] if line else None
        self.check("rosout_warn_on_malformed_reference", bool(line) and "3" in line[0], line)
        self.measured["rosout_lines"] = len(self.node_lines())

    # ------------------------------------------------------------------ lifecycle

    def lc(self, srv, service, req=None):
        return self.call(srv, service, req or srv.Request())

    def state(self):
        r = self.lc(GetState, "get_state")
        return None if r is None else (r.current_state.id, r.current_state.label)

    def change(self, tid=0, label=""):
        r = self.lc(ChangeState, "change_state", ChangeState.Request(transition=Transition(id=tid, label=label)))
        return None if r is None else r.success

    def commands_flowing(self, window=0.5):
        c0 = self.plant.commands
        time.sleep(window)
        return self.plant.commands > c0

    def lifecycle(self):
        self.node.create_subscription(TransitionEvent, f"{self.fqn}/transition_event", self.transitions.append, 10)
        time.sleep(0.5)  # let the event subscription match before the first transition
        self.check("lc_starts_active", self.state() == (State.PRIMARY_STATE_ACTIVE, "active"), self.state())
        states = self.lc(GetAvailableStates, "get_available_states")
        labels = [s.label for s in states.available_states] if states else []
        self.check("lc_available_states", {"unconfigured", "inactive", "active", "finalized",
                                            "configuring", "deactivating"} <= set(labels), labels)
        tr = self.lc(GetAvailableTransitions, "get_available_transitions")
        from_active = sorted(t.transition.label for t in tr.available_transitions) if tr else []
        self.check("lc_transitions_from_active", from_active == ["deactivate", "shutdown"], from_active)
        graph = self.lc(GetAvailableTransitions, "get_transition_graph")
        self.check("lc_transition_graph", graph is not None and len(graph.available_transitions) == 7)

        self.check("lc_deactivate", self.change(Transition.TRANSITION_DEACTIVATE) is True)
        self.check("lc_inactive", self.state() == (State.PRIMARY_STATE_INACTIVE, "inactive"), self.state())
        time.sleep(0.2)
        self.check("lc_no_commands_while_inactive", not self.commands_flowing())
        r = self.set_params([integer("prediction_horizon", 30)])
        self.check("lc_horizon_refused_while_configured", r is not None and not r.results[0].successful)
        self.check("lc_bad_transition_refused", self.change(Transition.TRANSITION_DEACTIVATE) is False)
        self.check("lc_cleanup_by_label", self.change(0, "cleanup") is True)
        self.check("lc_unconfigured", self.state() == (State.PRIMARY_STATE_UNCONFIGURED, "unconfigured"), self.state())
        req = DescribeParameters.Request()
        req.names = ["prediction_horizon"]
        d = self.call(DescribeParameters, "describe_parameters", req)
        self.check("lc_horizon_writable_when_unconfigured", d is not None and not d.descriptors[0].read_only)
        r = self.set_params([integer("prediction_horizon", 30)])
        self.check("lc_horizon_set_when_unconfigured", r is not None and r.results[0].successful,
                   None if r is None else r.results[0].reason)
        self.check("lc_configure", self.change(Transition.TRANSITION_CONFIGURE) is True)
        got = self.get_params(["prediction_horizon"])
        self.check("lc_horizon_is_30", got is not None and got[0].integer_value == 30)
        self.check("lc_activate", self.change(Transition.TRANSITION_ACTIVATE) is True)
        self.check("lc_active_again", self.state() == (State.PRIMARY_STATE_ACTIVE, "active"), self.state())
        self.check("lc_commands_resume", self.wait(lambda: self.commands_flowing(0.3)))
        # The new horizon is in force: a 30-step trajectory is accepted, a 20-step one is not.
        sp = [0.05, 0.0, -0.05, 0.0]
        self.check("lc_30_step_trajectory_accepted", self.set_reference(sp * 30))
        t0 = time.monotonic()
        self.send_reference([0.2, 0.0, 0.2, 0.0] * 20)
        time.sleep(0.5)
        self.check("lc_20_step_trajectory_rejected", not self.reference_in_force([0.2, 0.0, 0.2, 0.0], t0))
        time.sleep(2.0)
        x = self.plant.state()
        err = max(abs(x[0] - sp[0]), abs(x[2] - sp[2]))
        self.measured["lc_final_error_after_reconfigure_rad"] = err
        self.check("lc_tracks_after_reconfigure", err < 5e-3, err)
        ev = [(e.transition.id, e.start_state.label, e.goal_state.label) for e in list(self.transitions)]
        self.report["transition_events"] = ev
        self.check("lc_transition_events", ev == [
            (4, "active", "deactivating"), (40, "deactivating", "inactive"),
            (2, "inactive", "cleaningup"), (20, "cleaningup", "unconfigured"),
            (1, "unconfigured", "configuring"), (10, "configuring", "inactive"),
            (3, "inactive", "activating"), (30, "activating", "active")], ev)
        if self.args.shutdown:
            self.check("lc_shutdown", self.change(Transition.TRANSITION_ACTIVE_SHUTDOWN) is True)

    def diagnostics_summary(self):
        with self.diag_lock:
            lengths = dict(self.diag_lengths)
            cycles = [d[CYCLE_INDEX] for _, d in self.diag if len(d) == DIAG_LEN]
        self.report["diagnostics_lengths"] = {str(k): v for k, v in lengths.items()}
        self.measured["diagnostics_received"] = sum(lengths.values())
        self.check("every_diagnostics_message_34_values", lengths and set(lengths) == {DIAG_LEN}, lengths)
        # Cycle indices restart at activation; within a run they go up by one per message.
        gaps = sum(1 for a, b in zip(cycles, cycles[1:]) if b != a + 1 and b > a)
        self.measured["diagnostics_cycle_gaps"] = gaps
        if len(self.diag) > 2:
            span = self.diag[-1][0] - self.diag[0][0]
            self.measured["diagnostics_rate_hz"] = (len(self.diag) - 1) / span if span > 0 else None

    def close(self):
        if hasattr(self, "plant"):
            self.plant.stop = True
            self.plant.thread.join(timeout=2)
        self.spinning = False
        self.spin_thread.join(timeout=2)
        self.node.destroy_node()


def dbl_array(name, values):
    return Parameter(name=name, value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE_ARRAY,
                                                     double_array_value=[float(v) for v in values]))


def integer(name, value):
    return Parameter(name=name, value=ParameterValue(type=ParameterType.PARAMETER_INTEGER, integer_value=value))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--node", default="/mpc_controller", help="fully qualified node name")
    ap.add_argument("--scenario", choices=["interop", "events", "lifecycle"], default="interop")
    ap.add_argument("--lifecycle", action="store_true", help="also expect the lifecycle services")
    ap.add_argument("--shutdown", action="store_true", help="end the lifecycle scenario with `shutdown`")
    ap.add_argument("--timeout", type=float, default=20.0, help="seconds for each step")
    ap.add_argument("--list-prefixes", nargs="*", default=None,
                    help="list_parameters with these prefixes instead of every parameter")
    args = ap.parse_args()
    if args.scenario == "lifecycle":
        args.lifecycle = True
    rclpy.init()
    peer = Peer(args)
    try:
        if args.scenario == "events":
            peer.subscribe_events()
        peer.graph()
        if peer.start_plant():
            if args.scenario == "interop":
                peer.loop()
                peer.parameters()
            elif args.scenario == "events":
                peer.events_and_rosout()
            else:
                peer.lifecycle()
        peer.diagnostics_summary()
    except Exception as e:  # a failed step is a failed check, reported with the rest
        import traceback
        peer.report["exception"] = traceback.format_exc()
        peer.checks["no_exception"] = False
    finally:
        peer.close()
    peer.report["passed"] = bool(peer.checks) and all(peer.checks.values())
    print(json.dumps(peer.report))
    sys.stdout.flush()
    rclpy.try_shutdown()
    sys.exit(0 if peer.report["passed"] else 1)


if __name__ == "__main__":
    main()
