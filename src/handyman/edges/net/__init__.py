"""The network edge: UDP sockets, the fault relay, sealed datagrams with their key and
replay-state files."""
