#!/usr/bin/python3
"""Holds connections to a server while a benchmark runs: `idle` ones (served once, then kept
open with keep-alive) or `slowloris` ones (a header byte every few seconds). Runs until killed.
Usage: hold_clients.py HOST PORT idle|slowloris COUNT"""
import socket
import sys
import time

host, port, kind, count = sys.argv[1], int(sys.argv[2]), sys.argv[3], int(sys.argv[4])
held = []
for i in range(count):
    s = socket.create_connection((host, port))
    if kind == "idle":
        s.sendall(b"GET /health HTTP/1.1\r\nHost: x\r\n\r\n")
        s.recv(4096)
    held.append(s)
print(f"holding {len(held)} {kind} connections", flush=True)
trickle = b"GET /health HTTP/1.1\r\nHost: x\r\nX-Slow: " + b"a" * 4096
at = 0
while True:
    time.sleep(1.0)
    if kind != "slowloris":
        continue
    # One byte on each; a connection the server cut off is opened again, as an attacker would.
    for i, s in enumerate(held):
        try:
            s.send(trickle[at % len(trickle):at % len(trickle) + 1])
        except OSError:
            s.close()
            held[i] = socket.create_connection((host, port))
    at += 1
