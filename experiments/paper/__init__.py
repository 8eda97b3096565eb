"""The paper: the registry of its runs, the ambiguity ledger, reproduce, the figures."""
