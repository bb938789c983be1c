"""What the abuse clients share (rapid_reset.py, idle_clients.py): the
loopback-only address and --source arguments, a plain-TCP HTTP/2 client
connection, and the HEADERS of a gRPC call. Debian's python3-h2."""
import socket

import h2.config
import h2.connection

LOOPBACK = ("127.0.0.1", "localhost", "::1")


def add_connection_arguments(parser):
    parser.add_argument("address", help="HOST:PORT of the server (loopback)")
    parser.add_argument("--source", default="", help="local address to connect from (e.g. 127.0.0.2: another client)")


def loopback_address(parser, args):
    """(host, port) of args.address; a parser error for any but a loopback host."""
    host, _, port = args.address.rpartition(":")
    if host not in LOOPBACK:
        parser.error("loopback addresses only")
    return host, int(port)


def connect(host, port, source):
    """A TCP connection from `source` ("" = any) with the HTTP/2 preface and
    SETTINGS queued (not sent): (socket, H2Connection)."""
    sock = socket.create_connection((host, port), timeout=5, source_address=(source, 0) if source else None)
    conn = h2.connection.H2Connection(config=h2.config.H2Configuration(client_side=True, header_encoding="utf-8"))
    conn.initiate_connection()
    return sock, conn


def grpc_headers(path, host, port):
    return [(":method", "POST"), (":scheme", "http"), (":path", path), (":authority", f"{host}:{port}"),
            ("content-type", "application/grpc"), ("te", "trailers")]
