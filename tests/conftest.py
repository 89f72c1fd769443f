"""Fixtures shared by several test files (plain helpers are in ``_helpers.py``)."""

from __future__ import annotations

import socket
from collections.abc import Iterator
from pathlib import Path

import pytest

from handyman.edges.library import default_library_path, load_library


@pytest.fixture(scope="module")
def lib():
    """The shipped gesture library, loaded once per test module (as each module did)."""
    return load_library()


@pytest.fixture(scope="session")
def library_text() -> str:
    """The shipped gesture library's TOML text."""
    return Path(default_library_path()).read_text(encoding="utf-8")


@pytest.fixture
def udp_listener() -> Iterator[socket.socket]:
    """A UDP socket bound to 127.0.0.1 on a free port: the port is taken, and datagrams
    sent to it are accepted (and never read)."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        yield s
