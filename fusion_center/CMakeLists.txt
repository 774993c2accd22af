# fusion_center
