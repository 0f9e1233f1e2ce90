#!/usr/bin/env python3
"""A socket client that sends {"cmd":"watch"} and then never reads (a hung GUI): the daemon
must drop it without delaying anyone. usage: stuck_client.py SOCKET SECONDS"""
import socket
import sys
import time

s = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
s.connect(sys.argv[1])
s.sendall(b'{"cmd":"watch"}\n')
time.sleep(float(sys.argv[2]))
