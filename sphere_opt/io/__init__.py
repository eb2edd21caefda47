"""Problem files, result folders, figures and animations."""
