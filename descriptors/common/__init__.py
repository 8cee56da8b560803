"""What every layer may use: facts about the machine, atomic files, provenance records."""
