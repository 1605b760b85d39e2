# muscles: no sources yet (see README.md)
