"""Project-wide building blocks with no domain knowledge, which problems/ and benchmark/ build on."""
