"""Verification only; no production module imports it. ``book/``: the Liu & Liu book
code's fluid cases and their parity; ``solid/``: the solid verification cases and the
damage tensile bar."""
