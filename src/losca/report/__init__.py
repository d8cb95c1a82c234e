"""Reports: figures and the paper's reproduction."""
