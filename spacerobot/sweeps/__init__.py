"""Shipped sweep specs (TOML), read as package data."""
