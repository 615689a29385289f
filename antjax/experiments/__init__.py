"""Paper experiments built from ordinary ``antjax evolve`` runs (resumable folders)."""
