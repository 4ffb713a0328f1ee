// placeholder: implemented by the output work
