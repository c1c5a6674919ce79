// Placeholder: written by the component's author.
