# neuro: no sources yet (see README.md)
