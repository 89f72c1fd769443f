"""The master side after recognition: state machine, guard, displacement, the per-frame
pipeline and its link schedule (:mod:`~handyman.core.master.session`)."""
