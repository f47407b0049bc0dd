"""The Qt-free model of what is shown: the viewer state, playback of clips, where a rig comes from."""
