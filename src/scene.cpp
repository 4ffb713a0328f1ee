// placeholder: implemented by the scene work
