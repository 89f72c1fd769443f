"""Everything that touches the outside world: glove ports and files, UDP, key files, the
master and slave loops, MuJoCo."""
