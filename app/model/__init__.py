"""The Qt-free model of what is shown: viewer state, clip playback, where a rig comes from."""
