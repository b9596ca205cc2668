"""Outputs of a run: summary and trace files, run folders, Rerun recordings, the HTML report."""
