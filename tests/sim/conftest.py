"""Fixtures for tests that need the Menagerie robot models."""

from __future__ import annotations
