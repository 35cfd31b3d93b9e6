"""2D search over a large area whose *stay* action hands over to a 3D local agent."""
