"""The programs people run: the ``vkrender`` command line, the gallery, the device report."""
