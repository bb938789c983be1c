#!/usr/bin/python3
"""HTTP/2 rapid reset (CVE-2023-44487) against a gRPC server, bounded.

One plain TCP connection opens streams (the HEADERS of a unary gRPC call,
GetStats by default) and resets each at once with RST_STREAM(CANCEL), until
--streams are sent, --seconds have passed, or the server closes the
connection; with --reconnect, a closed connection is replaced by a new one
(what an attacker does against a proxy that closes a connection after N
requests). Prints one JSON line: streams sent, connections, seconds, and how
the last connection ended. Loopback use only; Debian's python3-h2.

    /usr/bin/python3 tests/abuse/rapid_reset.py 127.0.0.1:50051 --streams 20000 --seconds 10
    /usr/bin/python3 tests/abuse/rapid_reset.py 127.0.0.1:50050 --reconnect --source 127.0.0.2
"""
import argparse
import json
import sys
import time

import h2.errors
import h2.events
import h2.exceptions

import h2_client


def parse_args():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    h2_client.add_connection_arguments(parser)
    parser.add_argument("--streams", type=int, default=20000, help="streams to open and reset (at most)")
    parser.add_argument("--seconds", type=float, default=10.0, help="stop after this long")
    parser.add_argument("--path", default="/placerec.v1.PlaceRecognition/GetStats", help="the gRPC method")
    parser.add_argument("--reconnect", action="store_true",
                        help="when the peer closes the connection, open another and go on (a proxy's per-connection bound)")
    args = parser.parse_args()
    return (args, *h2_client.loopback_address(parser, args))


def drain(sock, conn):
    """Reads what the server sent without blocking; False once it has closed or sent GOAWAY."""
    try:
        data = sock.recv(1 << 16)
    except BlockingIOError:
        return True
    if not data:
        return False
    events = conn.receive_data(data)
    pending = conn.data_to_send()
    if pending:
        sock.sendall(pending)
    return not any(isinstance(e, h2.events.ConnectionTerminated) for e in events)


def connect(args, host, port):
    sock, conn = h2_client.connect(host, port, args.source)
    sock.sendall(conn.data_to_send())
    sock.setblocking(False)
    return sock, conn


def reset_streams(sock, conn, headers, budget, deadline):
    """Opens and resets streams on one connection until `budget` are sent,
    the deadline passes or the peer closes it; (sent, why it ended)."""
    sent = 0
    try:
        while sent < budget:
            if time.monotonic() > deadline:
                return sent, "time"
            stream_id = conn.get_next_available_stream_id()
            conn.send_headers(stream_id, headers)
            conn.reset_stream(stream_id, h2.errors.ErrorCodes.CANCEL)
            sent += 1
            if sent % 100 == 0:
                sock.sendall(conn.data_to_send())
                if not drain(sock, conn):
                    return sent, "closed by the server"
        sock.setblocking(True)
        sock.sendall(conn.data_to_send())
        return sent, "count"
    except (BrokenPipeError, ConnectionResetError, h2.exceptions.ProtocolError) as e:
        return sent, f"closed by the server ({type(e).__name__})"


def main():
    args, host, port = parse_args()
    headers = h2_client.grpc_headers(args.path, host, port)
    start = time.monotonic()
    deadline = start + args.seconds
    sent = 0
    connections = 0
    ended = "count"
    while sent < args.streams and time.monotonic() <= deadline:
        sock, conn = connect(args, host, port)
        connections += 1
        n, ended = reset_streams(sock, conn, headers, args.streams - sent, deadline)
        sent += n
        sock.close()
        if not (args.reconnect and ended.startswith("closed")):
            break
    print(json.dumps({"streams": sent, "connections": connections, "seconds": round(time.monotonic() - start, 2),
                      "ended": ended}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
