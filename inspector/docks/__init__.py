"""The inspector's docks. Each is a QDockWidget that shows numbers from the state, a
frame or a probe; none makes a GL call or holds shader source."""
