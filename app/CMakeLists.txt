# placeholder: the host helper writes app/
