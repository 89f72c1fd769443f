"""Session files: every stream of a teleoperation session in one MCAP file
(``docs/sessions.md``).

:mod:`.channels` (topics and schemas), :mod:`.records` (pure per-record conversion),
:mod:`.writer` (the file and the background recorder), :mod:`.master` and :mod:`.slave`
(the loops' hooks), :mod:`.merge` (both sides on one time base), :mod:`.reader`.
"""

from __future__ import annotations

from .channels import CHANNELS, FORMAT, FORMAT_VERSION, ROS2_SCHEMAS, Channel, channel
from .master import MasterRecording, RecordingLoop, WireTap, master_records
from .merge import clock_shift, merge_sessions, min_link_delay
from .reader import Message, Session, read_session
from .slave import RecordingReceiver, RecordingRobot, SlaveRecording
from .writer import Clock, Recorder, SessionWriter, host_clock, library_attachment

__all__ = [
    "CHANNELS",
    "FORMAT",
    "FORMAT_VERSION",
    "ROS2_SCHEMAS",
    "Channel",
    "Clock",
    "MasterRecording",
    "Message",
    "Recorder",
    "RecordingLoop",
    "RecordingReceiver",
    "RecordingRobot",
    "Session",
    "SessionWriter",
    "SlaveRecording",
    "WireTap",
    "channel",
    "clock_shift",
    "host_clock",
    "library_attachment",
    "master_records",
    "merge_sessions",
    "min_link_delay",
    "read_session",
]
