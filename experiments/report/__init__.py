"""REPORT.md, written from results/ only."""
