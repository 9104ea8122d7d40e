world:
	kind: maze
