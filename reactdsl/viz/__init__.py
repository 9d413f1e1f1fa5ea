"""Pictures of what the compiler derived: ``modegraph`` draws the mode graph (Graphviz DOT
text, and SVG/PNG through matplotlib, which needs no Graphviz installation)."""
