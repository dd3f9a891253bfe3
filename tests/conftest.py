"""Shared pytest configuration for the Teleimpedance & Haptics Console suite.

Kept deliberately free of imports from the project's packages and third-party
libraries, so that every test module (including the pure-math layering test)
can be collected on its own.
"""
