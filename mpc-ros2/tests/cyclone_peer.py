#!/usr/bin/env python3
"""An independent DDS peer for the mpc-ros2 node: Eclipse Cyclone DDS (PyPI `cyclonedds`).

Talks to the node exactly as a ROS 2 tool would at the DDS level, with its own type
definitions (the ROS 2 IDL of std_msgs and rcl_interfaces), not with anything from the Rust
side:

1. subscribes `rt/<node>/diagnostics` (std_msgs::msg::dds_::Float64MultiArray_) and checks the
   self-describing layout (nx, nu first; 5 + 3nx + nu + 15 values);
2. publishes a setpoint on `rt/<node>/reference` until the diagnostics show it as the
   reference in force;
3. calls `<node>/set_parameters` (rq/…Request, rr/…Reply) with a valid Q_diag (must succeed)
   and a prediction_horizon change (must be refused, with a reason).

Service layouts: `--mapping fastdds` sends the bare request (the "enhanced" RPC mapping of
rmw_fastrtps_cpp: the request id travels as the sample identity); `--mapping cyclone` puts
rmw_cyclonedds_cpp's 16-byte header (client guid, sequence number) in front of the request and
expects it echoed in front of the reply.

Prints one JSON object on stdout and exits 0 when every check passed, 1 otherwise, 2 on a
usage/setup error. Every wait is bounded by --timeout.

Run it with CYCLONEDDS_URI pointing at a loopback-only configuration (the Rust test writes
one), e.g.:
  <CycloneDDS><Domain Id="any"><General><Interfaces><NetworkInterface name="lo"
  multicast="false"/></Interfaces><AllowMulticast>false</AllowMulticast></General><Discovery>
  <ParticipantIndex>auto</ParticipantIndex><Peers><Peer address="127.0.0.1"/></Peers>
  </Discovery></Domain></CycloneDDS>
"""

import argparse
import json
import sys
import time
from dataclasses import dataclass, field

try:
    from cyclonedds.core import Qos, Policy
    from cyclonedds.domain import DomainParticipant
    from cyclonedds.topic import Topic
    from cyclonedds.pub import DataWriter
    from cyclonedds.sub import DataReader
    from cyclonedds.idl import IdlStruct
    from cyclonedds.idl.types import sequence, uint8, uint32, int64, uint64, float64
    import cyclonedds.idl.annotations as annotate
    from cyclonedds.util import duration
except ImportError as e:  # the Rust test checks for the module before running this
    print(json.dumps({"error": f"python cyclonedds is not installed: {e}"}))
    sys.exit(2)


# ---------------------------------------------------------------- std_msgs


@dataclass
@annotate.final
class MultiArrayDimension(IdlStruct, typename="std_msgs.msg.dds_.MultiArrayDimension_"):
    label: str
    size: uint32
    stride: uint32


@dataclass
@annotate.final
class MultiArrayLayout(IdlStruct, typename="std_msgs.msg.dds_.MultiArrayLayout_"):
    dim: sequence[MultiArrayDimension]
    data_offset: uint32


@dataclass
@annotate.final
class Float64MultiArray(IdlStruct, typename="std_msgs.msg.dds_.Float64MultiArray_"):
    layout: MultiArrayLayout
    data: sequence[float64]


# ---------------------------------------------------------------- rcl_interfaces


@dataclass
@annotate.final
class ParameterValue(IdlStruct, typename="rcl_interfaces.msg.dds_.ParameterValue_"):
    type: uint8
    bool_value: bool
    integer_value: int64
    double_value: float64
    string_value: str
    byte_array_value: sequence[uint8]
    bool_array_value: sequence[bool]
    integer_array_value: sequence[int64]
    double_array_value: sequence[float64]
    string_array_value: sequence[str]


@dataclass
@annotate.final
class Parameter(IdlStruct, typename="rcl_interfaces.msg.dds_.Parameter_"):
    name: str
    value: ParameterValue


@dataclass
@annotate.final
class SetParametersResult(IdlStruct, typename="rcl_interfaces.msg.dds_.SetParametersResult_"):
    successful: bool
    reason: str


@dataclass
@annotate.final
class SetParametersRequest(IdlStruct, typename="rcl_interfaces.srv.dds_.SetParameters_Request_"):
    parameters: sequence[Parameter]


@dataclass
@annotate.final
class SetParametersResponse(IdlStruct, typename="rcl_interfaces.srv.dds_.SetParameters_Response_"):
    results: sequence[SetParametersResult]


# rmw_cyclonedds_cpp's layout: the same type names, with a header in front.
@dataclass
@annotate.final
class CycloneSetParametersRequest(IdlStruct, typename="rcl_interfaces.srv.dds_.SetParameters_Request_"):
    client_guid: uint64
    sequence_number: int64
    parameters: sequence[Parameter]


@dataclass
@annotate.final
class CycloneSetParametersResponse(IdlStruct, typename="rcl_interfaces.srv.dds_.SetParameters_Response_"):
    client_guid: uint64
    sequence_number: int64
    results: sequence[SetParametersResult]


PARAMETER_INTEGER = 2
PARAMETER_DOUBLE_ARRAY = 8


def value(ptype, integer=0, doubles=()):
    return ParameterValue(
        type=ptype, bool_value=False, integer_value=integer, double_value=0.0, string_value="",
        byte_array_value=[], bool_array_value=[], integer_array_value=[],
        double_array_value=list(doubles), string_array_value=[])


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--domain", type=int, required=True)
    ap.add_argument("--node", default="/mpc_controller", help="fully qualified node name")
    ap.add_argument("--mapping", choices=["fastdds", "cyclone"], default="fastdds")
    ap.add_argument("--reference", default="0.1,0,-0.1,0", help="comma-separated setpoint (nx values)")
    ap.add_argument("--q-diag", default="50,1,50,1", help="a valid Q_diag to set")
    ap.add_argument("--timeout", type=float, default=20.0, help="seconds for each step")
    args = ap.parse_args()

    node = args.node.strip("/")
    reference = [float(x) for x in args.reference.split(",")]
    q_diag = [float(x) for x in args.q_diag.split(",")]
    report = {"mapping": args.mapping, "checks": {}}
    checks = report["checks"]

    dp = DomainParticipant(args.domain)
    # Reliable, volatile, keep-last 10: ROS 2's default profile. XCDR1 as ROS 2 uses it.
    qos = Qos(
        Policy.Reliability.Reliable(duration(seconds=1)),
        Policy.Durability.Volatile,
        Policy.History.KeepLast(10),
        Policy.DataRepresentation(use_cdrv0_representation=True),
    )

    # 1. diagnostics
    diag_reader = DataReader(dp, Topic(dp, f"rt/{node}/diagnostics", Float64MultiArray), qos=qos)
    samples = []
    end = time.monotonic() + args.timeout
    while len(samples) < 5 and time.monotonic() < end:
        samples.extend(diag_reader.take(N=50))
        time.sleep(0.01)
    checks["diagnostics_received"] = len(samples) >= 5
    if samples:
        d = samples[-1].data
        nx, nu = int(d[0]), int(d[1])
        report["diagnostics_len"] = len(d)
        report["nx"], report["nu"] = nx, nu
        checks["diagnostics_layout"] = len(d) == 5 + 3 * nx + nu + 15
        cycles = [s.data[5 + 3 * nx + nu + 8] for s in samples]
        checks["cycle_index_increases"] = all(b > a for a, b in zip(cycles, cycles[1:]))
    else:
        nx = len(reference)

    # 2. reference
    ref_writer = DataWriter(dp, Topic(dp, f"rt/{node}/reference", Float64MultiArray), qos=qos)
    seen = False
    end = time.monotonic() + args.timeout
    next_send = 0.0
    while not seen and time.monotonic() < end:
        if time.monotonic() >= next_send:
            ref_writer.write(Float64MultiArray(layout=MultiArrayLayout(dim=[], data_offset=0), data=reference))
            next_send = time.monotonic() + 0.2
        for s in diag_reader.take(N=50):
            r = list(s.data[5 + nx:5 + 2 * nx])
            if len(r) == len(reference) and all(abs(a - b) < 1e-12 for a, b in zip(r, reference)):
                seen = True
        time.sleep(0.01)
    checks["reference_in_force"] = seen

    # 3. set_parameters
    cyclone = args.mapping == "cyclone"
    req_t = Topic(dp, f"rq/{node}/set_parametersRequest",
                  CycloneSetParametersRequest if cyclone else SetParametersRequest)
    rep_t = Topic(dp, f"rr/{node}/set_parametersReply",
                  CycloneSetParametersResponse if cyclone else SetParametersResponse)
    req_writer = DataWriter(dp, req_t, qos=qos)
    rep_reader = DataReader(dp, rep_t, qos=qos)
    guid = 0x0123456789ABCDEF
    seq = [0]

    def call(params):
        """Sends until a reply arrives (a request sent before discovery matched is lost)."""
        for _ in rep_reader.take(N=100):
            pass
        end = time.monotonic() + args.timeout
        while time.monotonic() < end:
            seq[0] += 1
            if cyclone:
                req_writer.write(CycloneSetParametersRequest(client_guid=guid, sequence_number=seq[0], parameters=params))
            else:
                req_writer.write(SetParametersRequest(parameters=params))
            resend = time.monotonic() + 0.5
            while time.monotonic() < resend:
                for r in rep_reader.take(N=10):
                    if cyclone and (r.client_guid != guid or r.sequence_number != seq[0]):
                        continue
                    return [{"successful": x.successful, "reason": x.reason} for x in r.results]
                time.sleep(0.01)
        return None

    ok = call([Parameter(name="Q_diag", value=value(PARAMETER_DOUBLE_ARRAY, doubles=q_diag))])
    report["set_q_diag"] = ok
    checks["set_q_diag_accepted"] = bool(ok) and ok[0]["successful"]
    refused = call([Parameter(name="prediction_horizon", value=value(PARAMETER_INTEGER, integer=5))])
    report["set_horizon"] = refused
    checks["set_horizon_refused_with_reason"] = (
        bool(refused) and not refused[0]["successful"] and "reconfigure" in refused[0]["reason"])

    report["passed"] = all(checks.values())
    print(json.dumps(report))
    sys.exit(0 if report["passed"] else 1)


if __name__ == "__main__":
    main()
