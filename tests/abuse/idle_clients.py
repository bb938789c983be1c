#!/usr/bin/python3
"""Idle clients against a gRPC server, bounded: --connections plain TCP
connections, each with the HTTP/2 preface and SETTINGS, and on each
--streams calls opened (HEADERS only, no message: an idle StreamFrames by
default), all held for --seconds, then closed. Prints one JSON line: the
connections opened, the streams sent (the server refuses those beyond its
SETTINGS_MAX_CONCURRENT_STREAMS) and the connections it closed meanwhile.
Loopback use only; Debian's python3-h2.

    /usr/bin/python3 tests/abuse/idle_clients.py 127.0.0.1:50051 --connections 1000 --seconds 20
    /usr/bin/python3 tests/abuse/idle_clients.py 127.0.0.1:50051 --connections 5 --streams 100
    /usr/bin/python3 tests/abuse/idle_clients.py 127.0.0.1:50051 --connections 1 --streams 1 --trickle 0.1

With --trickle S, every stream then sends its message one byte every S
seconds (the gRPC frame header of a message as large as --max-message-bytes
allows, then its bytes), a careless or hostile slow sender.
"""
import argparse
import json
import selectors
import sys
import time

import h2.events
import h2.exceptions

import h2_client


def parse_args():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    h2_client.add_connection_arguments(parser)
    parser.add_argument("--connections", type=int, default=1000)
    parser.add_argument("--streams", type=int, default=0, help="calls opened on each connection")
    parser.add_argument("--seconds", type=float, default=20.0, help="how long they are held")
    parser.add_argument("--path", default="/placerec.v1.PlaceRecognition/StreamFrames")
    parser.add_argument("--trickle", type=float, default=0.0, help="seconds between the bytes each stream sends")
    args = parser.parse_args()
    return (args, *h2_client.loopback_address(parser, args))


def open_connection(host, port, args):
    sock, conn = h2_client.connect(host, port, args.source)
    headers = h2_client.grpc_headers(args.path, host, port)
    opened = 0
    for _ in range(args.streams):
        try:
            conn.send_headers(conn.get_next_available_stream_id(), headers)
            opened += 1
        except h2.exceptions.TooManyStreamsError:
            break
    sock.sendall(conn.data_to_send())
    sock.setblocking(False)
    return sock, conn, opened


# A gRPC message header: not compressed, 16 MB long; its bytes never all arrive.
MESSAGE_HEADER = b"\x00" + (16 << 20).to_bytes(4, "big")


def trickle_byte(selector, sent):
    """Sends the next byte of every stream's message; the count of bytes sent per stream."""
    byte = MESSAGE_HEADER[sent:sent + 1] or b"\x00"
    for key in list(selector.get_map().values()):
        sock, conn = key.fileobj, key.data
        for stream_id in list(conn.streams):
            try:
                conn.send_data(stream_id, byte)
            except h2.exceptions.ProtocolError:
                pass
        try:
            sock.sendall(conn.data_to_send())
        except (BlockingIOError, ConnectionError):
            pass
    return sent + 1


def main():
    args, host, port = parse_args()
    selector = selectors.DefaultSelector()
    streams = 0
    for _ in range(args.connections):
        sock, conn, opened = open_connection(host, port, args)
        streams += opened
        selector.register(sock, selectors.EVENT_READ, conn)
    closed = 0
    trickled = 0
    next_byte = time.monotonic()
    deadline = time.monotonic() + args.seconds
    while time.monotonic() < deadline and selector.get_map():
        if args.trickle > 0 and time.monotonic() >= next_byte:
            trickled = trickle_byte(selector, trickled)
            next_byte += args.trickle
        for key, _ in selector.select(timeout=args.trickle if args.trickle > 0 else 0.5):
            sock, conn = key.fileobj, key.data
            try:
                data = sock.recv(1 << 16)
                events = conn.receive_data(data) if data else []
                sock.sendall(conn.data_to_send())
            except (ConnectionError, h2.exceptions.ProtocolError):
                data, events = b"", []
            if not data or any(isinstance(e, h2.events.ConnectionTerminated) for e in events):
                selector.unregister(sock)
                sock.close()
                closed += 1
    for key in list(selector.get_map().values()):
        key.fileobj.close()
    print(json.dumps({"connections": args.connections, "streams": streams, "bytes_per_stream": trickled,
                      "closed_by_server": closed}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
