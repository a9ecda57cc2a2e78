"""Our own studies and the tooling of our docs: not part of the installed product (the
package is ``problems``, ``algorithms`` and ``benchmark``); run from a checkout."""
