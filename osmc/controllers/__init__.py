"""Control laws, named after the law (not the plant), sharing one interface."""
